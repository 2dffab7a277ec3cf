# jamlines: toolkit for jammed bidisperse granular packings.
# One library per folder (formats, producer, analysis) with a namespaced alias;
# producer and analysis depend on formats only (see README "Architecture").
cmake_minimum_required(VERSION 3.20)
project(jamlines VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(JAMLINES_BUILD_TESTS "Build the GoogleTest suite" ON)
option(JAMLINES_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(JAMLINES_WERROR "Treat warnings in jamlines' own code as errors" OFF)
option(JAMLINES_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(JAMLINES_FUZZ "Build the libFuzzer targets of fuzz/ (clang only; implies the sanitizers)" OFF)

# Sanitizers on every target (the project's own and the tests), so that a test run is a
# sanitizer run; UBSan stops at the first report, as a test must fail on it.
if(JAMLINES_SANITIZE OR JAMLINES_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(JAMLINES_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "JAMLINES_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GSL REQUIRED)
find_package(Boost 1.74 REQUIRED CONFIG COMPONENTS headers graph)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)

# Warnings for the project's own targets only (not for third-party headers).
add_library(jamlines_warnings INTERFACE)
target_compile_options(jamlines_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       $<$<BOOL:${JAMLINES_WERROR}>:-Werror>)

# The HDF5 C library as one imported target (Debian's FindHDF5 gives variables).
add_library(jamlines_hdf5 INTERFACE)
target_include_directories(jamlines_hdf5 SYSTEM INTERFACE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(jamlines_hdf5 INTERFACE ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
target_compile_definitions(jamlines_hdf5 INTERFACE ${HDF5_C_DEFINITIONS} ${HDF5_DEFINITIONS})

add_subdirectory(formats)
add_subdirectory(producer)
add_subdirectory(analysis)

if(JAMLINES_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
# The fuzz targets: libFuzzer executables with JAMLINES_FUZZ, and with the tests a replay of
# their seeds and of every input a fuzzer once crashed on (tests/fuzz/).
add_subdirectory(fuzz)
if(JAMLINES_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
