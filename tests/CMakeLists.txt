# One GoogleTest executable per tests/<area>/test_*.cpp, linked to that area's library,
# registered with gtest_discover_tests. Tests find sample files through JAMLINES_DATA_DIR
# and the built executables through JAMLINES_BIN_DIR.
function(jamlines_area_tests area lib)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/test_*.cpp)
  foreach(src IN LISTS srcs)
    get_filename_component(name ${src} NAME_WE)
    set(target ${area}_${name})
    add_executable(${target} ${src})
    target_link_libraries(${target} PRIVATE ${lib} GTest::gtest GTest::gtest_main jamlines_warnings)
    target_compile_definitions(${target} PRIVATE
      JAMLINES_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
      JAMLINES_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
      JAMLINES_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${area})
  endforeach()
endfunction()

jamlines_area_tests(formats jamlines::formats)
# The H5MD tests write foreign layouts with the HDF5 C API directly.
file(GLOB h5md_test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/formats/test_h5md*.cpp)
foreach(src IN LISTS h5md_test_srcs)
  get_filename_component(name ${src} NAME_WE)
  target_link_libraries(formats_${name} PRIVATE jamlines_hdf5)
endforeach()
jamlines_area_tests(producer jamlines::producer)
# The pair-force test runs the contact law's AVX-512 lane instantiation against the double
# one: compiled for the machine and without FMA contraction, as the producer's kernels.
target_compile_options(producer_test_pair_forces PRIVATE -ffp-contract=off -Wno-psabi
                       $<$<AND:$<BOOL:${JAMLINES_NATIVE}>,$<BOOL:${JAMLINES_HAS_MARCH_NATIVE}>>:-march=native>)
jamlines_area_tests(analysis jamlines::analysis)
# The JSON tests parse what --json writes and include the cli's to_json headers.
foreach(t analysis_test_json analysis_test_cli_info)
  target_link_libraries(${t} PRIVATE nlohmann_json::nlohmann_json)
endforeach()

# The producer's end-to-end tests run the built jamlines-produce: build it first.
if(TARGET producer_test_cli AND TARGET jamlines-produce)
  add_dependencies(producer_test_cli jamlines-produce)
endif()
# A test run by Debian's /usr/bin/python3 (exit 77 = skipped: it, or a package it needs, is
# missing): jamlines_python_test(NAME LABEL TIMEOUT SCRIPT [ARGS...]).
function(jamlines_python_test name label timeout script)
  if(EXISTS /usr/bin/python3)
    add_test(NAME ${name} COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/${script} ${ARGN})
  else()
    add_test(NAME ${name} COMMAND sh -c "echo '/usr/bin/python3 not found: skipped'; exit 77")
  endif()
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 LABELS ${label} TIMEOUT ${timeout})
endfunction()

# scripts/sweep.py (through workflow/Snakefile) and scripts/figures.py end to end on a micro sweep.
jamlines_python_test(scripts_figures scripts 300 tests/scripts/test_figures.py ${PROJECT_BINARY_DIR}/bin)
# scripts/diagram.py (seed means and standard errors) and figures.py --diagram on a synthetic sweep of
# hand-made point files: no simulation, a few seconds. jamlines (for the Furnas lines) when built.
jamlines_python_test(scripts_diagram scripts 120 tests/scripts/test_diagram.py ${PROJECT_BINARY_DIR}/bin)
# docs/cli/*.md against the commands' --help (scripts/make_cli_docs.py --check): fails when a help
# text, a description in docs/cli/src or the page list changed without regenerating docs/cli. The
# example outputs are not compared (timings and numbers of a DEM run vary between builds).
jamlines_python_test(docs_cli docs 120 scripts/make_cli_docs.py --check --bin-dir ${PROJECT_BINARY_DIR}/bin)
# workflow/Snakefile run by snakemake itself (dry run, refusal with --keep-going, an interrupted
# producer resumed); skipped when snakemake is missing.
jamlines_python_test(scripts_workflow scripts 300 tests/scripts/test_workflow.py ${PROJECT_BINARY_DIR}/bin)

# jamlines-produce --lammps-deck end to end (issue 25 §3): the deck of N = 500, delta = 0.41,
# X_S = 0.3 run by lmp serially and on 2 MPI ranks, its unloading dump read by jamlines series
# and transitions, phi_J against jamlines-produce's within 0.01; ~1 min. Exit 77 = skipped
# when lmp (Debian's lammps) is not installed.
if(EXISTS /usr/bin/python3)
  add_test(NAME scripts_lammps_deck COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/scripts/test_lammps_deck.py
                                            ${PROJECT_BINARY_DIR}/bin)
else()
  add_test(NAME scripts_lammps_deck COMMAND sh -c "echo '/usr/bin/python3 not found: skipped'; exit 77")
endif()
set_tests_properties(scripts_lammps_deck PROPERTIES SKIP_RETURN_CODE 77 LABELS scripts TIMEOUT 300)

# Crash safety end to end: jamlines-produce killed (SIGKILL) six times at random moments and
# in frame writes, checkpoints, list builds and file rebuilds; the file must read in jamlines,
# h5py and MDAnalysis and resume to the uninterrupted run's bits (bench/kill_campaign.py;
# its 50-kill campaign is bench/results/kill_campaign.md); ~1 min.
jamlines_python_test(scripts_kill_campaign scripts 600 bench/kill_campaign.py --kills 6 --seed 7
                     --bin ${PROJECT_BINARY_DIR}/bin)
# A file that the disk (here the file-size limit) cannot hold: one line, a non-zero exit, a readable file.
add_test(NAME scripts_full_disk COMMAND sh ${PROJECT_SOURCE_DIR}/tests/scripts/test_full_disk.sh ${PROJECT_BINARY_DIR}/bin)
set_tests_properties(scripts_full_disk PROPERTIES LABELS scripts TIMEOUT 120)
