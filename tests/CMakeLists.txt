find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests: one file per module; verification: analytical solutions, orders, balances.
file(GLOB SLMSIM_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
file(GLOB SLMSIM_VERIFICATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/verification/*.cpp)

add_executable(slmsim_unit_tests ${SLMSIM_UNIT_TESTS})
target_link_libraries(slmsim_unit_tests PRIVATE slmsim::slmsim GTest::gtest_main slmsim_warnings)
gtest_discover_tests(slmsim_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
# Under the sanitizers the unit tests' own files are compiled without optimisation (the library
# they test keeps the preset's -O1): a third less compile time for these files (measured on two of
# them: 15.4 -> 10.0 s and 8.1 -> 6.2 s of CPU), and their run time is spent in the library.
if(SLMSIM_SANITIZE)
  target_compile_options(slmsim_unit_tests PRIVATE -O0)
endif()

add_executable(slmsim_verification_tests ${SLMSIM_VERIFICATION_TESTS})
target_link_libraries(slmsim_verification_tests PRIVATE slmsim::slmsim GTest::gtest_main slmsim_warnings
  tomlplusplus::tomlplusplus)  # test_scenario_absorptivity reads the raw scenario keys
target_compile_definitions(slmsim_verification_tests PRIVATE SLMSIM_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/scenarios")
gtest_discover_tests(slmsim_verification_tests PROPERTIES LABELS "unit;verification" DISCOVERY_TIMEOUT 60)
if(SLMSIM_PCH)
  target_precompile_headers(slmsim_unit_tests PRIVATE ${SLMSIM_PCH_HEADERS} <gtest/gtest.h>)
  target_precompile_headers(slmsim_verification_tests PRIVATE ${SLMSIM_PCH_HEADERS} <gtest/gtest.h>)
endif()

# Command-line tests: bad input, exit codes, outputs opened by a real reader.
find_program(SLMSIM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SLMSIM_PYTHON)
  find_program(SLMSIM_PYTHON NAMES python3 REQUIRED)
endif()
file(GLOB SLMSIM_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_*.py)
foreach(test_file ${SLMSIM_CLI_TESTS})
  get_filename_component(test_name ${test_file} NAME_WE)
  add_test(NAME cli.${test_name}
    COMMAND ${SLMSIM_PYTHON} ${test_file} --slmsim $<TARGET_FILE:slmsim> --source ${CMAKE_SOURCE_DIR}
            --work ${CMAKE_CURRENT_BINARY_DIR}/cli_work/${test_name})
  set_tests_properties(cli.${test_name} PROPERTIES LABELS cli TIMEOUT 600)
endforeach()
# The MPI test exits 77 (skipped, with its reason) where mpirun is missing or slmsim has no MPI.
if(TEST cli.test_mpi)
  set_tests_properties(cli.test_mpi PROPERTIES SKIP_RETURN_CODE 77)
endif()
# A fresh clone has no timing history: start the longest tests first (seconds on 2 cores, measured),
# so that `ctest -j` does not end with one long test running alone.
foreach(pair test_scenarios:64 test_otm:47 test_mpi:45 test_restart:28 test_otm_petsc:24 test_readme_outputs:22
             test_laser_dem:21 test_sweep:20 test_outputs:17 test_usability:15 test_absorptivity:14
             test_determinism:13)
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 name)
  list(GET pair 1 cost)
  if(TEST cli.${name})
    set_tests_properties(cli.${name} PROPERTIES COST ${cost})
  endif()
endforeach()

# The Python module (docs/python.md): its API, and the example parameter study in reduced size.
if(TARGET slmsim_python)
  foreach(test_name test_module test_example)
    add_test(NAME python.${test_name}
      COMMAND ${SLMSIM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/${test_name}.py --source ${CMAKE_SOURCE_DIR}
              --work ${CMAKE_CURRENT_BINARY_DIR}/python_work/${test_name})
    set_tests_properties(python.${test_name} PROPERTIES LABELS python TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:slmsim_python>")
  endforeach()
endif()

# Documentation tests: citations of docs/*.md sections resolve, none point outside the repository.
add_test(NAME docs.test_citations
  COMMAND ${SLMSIM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_citations.py --source ${CMAKE_SOURCE_DIR})
set_tests_properties(docs.test_citations PROPERTIES LABELS docs TIMEOUT 120)
# Relative Markdown links of README.md and docs/ resolve (files and #anchors); docs/README.md indexes docs/.
add_test(NAME docs.test_links
  COMMAND ${SLMSIM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_links.py --source ${CMAKE_SOURCE_DIR})
set_tests_properties(docs.test_links PROPERTIES LABELS docs TIMEOUT 120)
