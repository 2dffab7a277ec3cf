# jamlines::formats: the snapshot model (Box, RunInfo, Frame) and every reader and writer.
file(GLOB JAMLINES_FORMATS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(jamlines_formats STATIC ${JAMLINES_FORMATS_SOURCES})
add_library(jamlines::formats ALIAS jamlines_formats)
target_include_directories(jamlines_formats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(jamlines_formats PUBLIC fmt::fmt PRIVATE jamlines_hdf5 jamlines_warnings)
target_compile_definitions(jamlines_formats PUBLIC JAMLINES_VERSION="${PROJECT_VERSION}")
# zlib (a dependency of libhdf5-dev): the H5MD writer deflates its frame chunks itself
# and stores them with H5Dwrite_chunk (formats/h5md_writer.cpp says why).
find_package(ZLIB REQUIRED)
target_link_libraries(jamlines_formats PRIVATE ZLIB::ZLIB)
