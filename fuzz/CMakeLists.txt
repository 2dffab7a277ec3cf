# Fuzz targets, one per reader: LAMMPS dump, MercuryDPM .data, H5MD, series.tsv.
# JAMLINES_FUZZ: fuzz_<name>, a libFuzzer executable (scripts/fuzz.sh runs them).
# With the tests: replay_<name>, the same target driven by replay_main.cpp, and the test
# fuzz_replay_<name> that runs it on the seeds in data/ and on tests/fuzz/<name>/.
set(JAMLINES_FUZZ_TARGETS lammps_dump mercury_data h5md series_tsv)
set(seeds_lammps_dump ${PROJECT_SOURCE_DIR}/data/sample.lammpstrj)
set(seeds_mercury_data ${PROJECT_SOURCE_DIR}/data/sample.data)
set(seeds_h5md ${PROJECT_SOURCE_DIR}/data/sample_small.h5)
set(seeds_series_tsv ${PROJECT_SOURCE_DIR}/data/figures_example/fig02_protocol.tsv)

foreach(name IN LISTS JAMLINES_FUZZ_TARGETS)
  set(lib jamlines::formats)
  if(name STREQUAL "series_tsv")
    set(lib jamlines::analysis)
  elseif(name STREQUAL "h5md")
    set(lib jamlines::formats jamlines_hdf5)  # the target counts the HDF5 objects left open
  endif()
  if(JAMLINES_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE ${lib} jamlines_warnings)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endif()
  if(JAMLINES_BUILD_TESTS)
    add_executable(replay_${name} fuzz_${name}.cpp replay_main.cpp)
    target_link_libraries(replay_${name} PRIVATE ${lib} jamlines_warnings)
    add_test(NAME fuzz_replay_${name}
             COMMAND replay_${name} ${seeds_${name}} ${PROJECT_SOURCE_DIR}/tests/fuzz/${name})
    set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS fuzz
                         ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  endif()
endforeach()
# The seeds of each target, one per line, for scripts/fuzz.sh.
foreach(name IN LISTS JAMLINES_FUZZ_TARGETS)
  string(APPEND seed_list "${name} ${seeds_${name}}\n")
endforeach()
file(WRITE ${PROJECT_BINARY_DIR}/fuzz_seeds.txt "${seed_list}")
