# jamlines::analysis: contact networks, rattlers, partials, transitions, fits, moduli.
# The executable `jamlines` is analysis/cli/*.cpp: one file per subcommand, each
# registering itself with cli/subcommand.hpp, so adding a subcommand touches no other file.
file(GLOB JAMLINES_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(jamlines_analysis STATIC ${JAMLINES_ANALYSIS_SOURCES})
add_library(jamlines::analysis ALIAS jamlines_analysis)
target_link_libraries(jamlines_analysis PUBLIC jamlines::formats Eigen3::Eigen GSL::gsl Boost::headers
                      OpenMP::OpenMP_CXX PRIVATE jamlines_warnings)

file(GLOB JAMLINES_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(jamlines ${JAMLINES_CLI_SOURCES})
target_link_libraries(jamlines PRIVATE jamlines::analysis CLI11::CLI11 nlohmann_json::nlohmann_json jamlines_warnings)
