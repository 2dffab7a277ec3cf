# jamlines::formats: the snapshot model (Box, RunInfo, Frame) and every reader and writer.
file(GLOB JAMLINES_FORMATS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(jamlines_formats STATIC ${JAMLINES_FORMATS_SOURCES})
add_library(jamlines::formats ALIAS jamlines_formats)
target_include_directories(jamlines_formats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(jamlines_formats PUBLIC fmt::fmt PRIVATE jamlines_hdf5 jamlines_warnings)
target_compile_definitions(jamlines_formats PUBLIC JAMLINES_VERSION="${PROJECT_VERSION}")
