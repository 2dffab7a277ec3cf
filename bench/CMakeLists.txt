# Benchmarks (not tests): each prints speeds and ratios measured in one run.
# Blocks are guarded with if(EXISTS ...) so that a benchmark whose source or whose
# library is not there yet never breaks the configure step.

# Producer: the floor of a step (fixed contact list + integration), see
# bench/README_bench_producer.md; driven by bench/producer/run_bench.sh.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/producer_floor.cpp AND TARGET jamlines::producer
   AND EXISTS ${PROJECT_SOURCE_DIR}/producer/integrator.hpp AND EXISTS ${PROJECT_SOURCE_DIR}/producer/protocol.hpp
   AND EXISTS ${PROJECT_SOURCE_DIR}/producer/placement.hpp)
  add_executable(producer_floor producer_floor.cpp)
  target_link_libraries(producer_floor PRIVATE jamlines::producer CLI11::CLI11 fmt::fmt jamlines_warnings)
  target_compile_options(producer_floor PRIVATE -ffp-contract=off -fopenmp-simd)  # as the producer's kernels
  # Dynamics::step at a fixed box from a checkpoint, fastest of many blocks (A/B of kernels).
  add_executable(step_from_checkpoint step_from_checkpoint.cpp)
  target_link_libraries(step_from_checkpoint PRIVATE jamlines::producer CLI11::CLI11 jamlines_warnings)
endif()

# Analysis: contact search, k-core, partials and `jamlines series` against the Python
# baseline bench/python/series_baseline.py; driven by bench/analysis_bench.sh.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/analysis_bench.cpp AND TARGET jamlines::analysis)
  add_executable(analysis_bench analysis_bench.cpp)
  target_link_libraries(analysis_bench PRIVATE jamlines::analysis CLI11::CLI11 fmt::fmt jamlines_warnings)
  target_compile_definitions(analysis_bench PRIVATE JAMLINES_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
                             JAMLINES_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(analysis_bench jamlines)
endif()

# Formats: speed of the LAMMPS dump and MercuryDPM .data readers (bench/text_readers.cpp).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/text_readers.cpp AND TARGET jamlines::formats)
  add_executable(bench_text_readers text_readers.cpp)
  target_link_libraries(bench_text_readers PRIVATE jamlines::formats CLI11::CLI11 fmt::fmt jamlines_warnings)
endif()
