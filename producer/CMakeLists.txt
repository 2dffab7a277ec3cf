# jamlines::producer: the DEM simulator (kernels in the library, CLI in main.cpp).
file(GLOB JAMLINES_PRODUCER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER JAMLINES_PRODUCER_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
add_library(jamlines_producer STATIC ${JAMLINES_PRODUCER_SOURCES})
add_library(jamlines::producer ALIAS jamlines_producer)
target_link_libraries(jamlines_producer PUBLIC jamlines::formats PRIVATE jamlines_warnings)

# No contraction into FMA: every floating-point operation stays as written, so a run is
# bit-identical whatever instruction set the compiler targets (results depend only on the
# seed). The producer runs one thread; -fopenmp-simd honours its `omp simd` loops only. The pair loop's 4-wide vectors use AVX where the target has
# it: JAMLINES_NATIVE (default ON) compiles the kernels for the build machine; OFF gives a
# portable x86-64 binary with the same results, slower in the pair loop.
option(JAMLINES_NATIVE "Compile the producer's kernels with -march=native" ON)
# -Wno-psabi: the pair loop's 4-wide vector helpers are internal (inlined), so the note
# that their ABI differs with and without AVX does not concern anyone.
target_compile_options(jamlines_producer PRIVATE -ffp-contract=off -fno-math-errno -fopenmp-simd -Wno-psabi)
if(JAMLINES_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native JAMLINES_HAS_MARCH_NATIVE)
  if(JAMLINES_HAS_MARCH_NATIVE)
    target_compile_options(jamlines_producer PRIVATE -march=native)
  endif()
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(jamlines-produce main.cpp)
  target_link_libraries(jamlines-produce PRIVATE jamlines::producer CLI11::CLI11 jamlines_warnings)
endif()
