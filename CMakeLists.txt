cmake_minimum_required(VERSION 3.25)
project(slmsim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SLMSIM_WERROR "Treat warnings as errors" ON)
option(SLMSIM_BUILD_TESTS "Build the test suite" ON)
option(SLMSIM_BUILD_BENCH "Build the benchmarks" ON)
option(SLMSIM_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(SLMSIM_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; see the fuzz preset)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_package(OpenMP REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)  # compressed VTK XML output (io/vtk_xml.cpp)

# Git revision for --version.
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE SLMSIM_GIT_REVISION
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT SLMSIM_GIT_REVISION)
  set(SLMSIM_GIT_REVISION "unknown")
endif()
configure_file(cmake/version.hpp.in ${CMAKE_BINARY_DIR}/generated/slmsim/version.hpp @ONLY)
configure_file(cmake/source_dir.hpp.in ${CMAKE_BINARY_DIR}/generated/slmsim/source_dir.hpp @ONLY)

add_library(slmsim_warnings INTERFACE)
target_compile_options(slmsim_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${SLMSIM_WERROR}>:-Werror>)
add_library(slmsim_fastmath INTERFACE)
# -fno-math-errno lets GCC vectorise sqrt; no -ffast-math (we need IEEE semantics and NaN checks).
target_compile_options(slmsim_fastmath INTERFACE -fno-math-errno -fno-trapping-math)
if(SLMSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

file(GLOB_RECURSE SLMSIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/slmsim/*.cpp)
add_library(slmsim_lib STATIC ${SLMSIM_SOURCES})
add_library(slmsim::slmsim ALIAS slmsim_lib)
# Unity build of the library (off by default; meant for the sanitizer build, the longest part of CI:
# batching 8 files per translation unit took 30 % less compile CPU on a sample of 8 files). Not yet on
# in the asan preset: with the files of this session the batches clash again (laser/sphere_grid.cpp's
# file-local `inf` against laser/ray_tracer_internal.hpp's), and every batch must be checked first.
# These files define file-local helpers under the same names as files they would be batched with.
option(SLMSIM_UNITY "Unity-build the library (8 files per translation unit)" OFF)
if(SLMSIM_UNITY)
  set_target_properties(slmsim_lib PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  set_source_files_properties(src/slmsim/otm/surface_fluxes.cpp src/slmsim/otm/tm_solver.cpp
                              src/slmsim/otm/tm_topology.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endif()
target_include_directories(slmsim_lib PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(slmsim_lib PUBLIC OpenMP::OpenMP_CXX Eigen3::Eigen fmt::fmt spdlog::spdlog
  PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json ZLIB::ZLIB slmsim_warnings slmsim_fastmath)

# PETSc (Debian's petsc-dev: KSP, GAMG, hypre, MUMPS) for the OTM linear-solver seam
# (src/slmsim/otm/linear_solver*.cpp, docs/otm_solvers.md); ON by default when pkg-config finds it.
# Only linear_solver*.cpp see PETSc's headers; the rest of the library is compiled as before.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(PETSC QUIET IMPORTED_TARGET PETSc)
  pkg_check_modules(SLMSIM_MPI QUIET IMPORTED_TARGET mpi)  # PETSc's headers include mpi.h
endif()
if(PETSC_FOUND AND SLMSIM_MPI_FOUND)
  set(SLMSIM_PETSC_DEFAULT ON)
else()
  set(SLMSIM_PETSC_DEFAULT OFF)
endif()
option(SLMSIM_WITH_PETSC "PETSc linear solvers for the OTM kinds" ${SLMSIM_PETSC_DEFAULT})
if(SLMSIM_WITH_PETSC)
  if(NOT PETSC_FOUND OR NOT SLMSIM_MPI_FOUND)
    message(FATAL_ERROR "SLMSIM_WITH_PETSC=ON needs PETSc (pkg-config PETSc) and MPI: apt-get install petsc-dev")
  endif()
  set(SLMSIM_PETSC_INCLUDES ${PETSC_INCLUDE_DIRS} ${SLMSIM_MPI_INCLUDE_DIRS})
  list(TRANSFORM SLMSIM_PETSC_INCLUDES PREPEND "-isystem")
  set_source_files_properties(src/slmsim/otm/linear_solver.cpp src/slmsim/otm/linear_solver_petsc.cpp
    PROPERTIES COMPILE_DEFINITIONS SLMSIM_WITH_PETSC COMPILE_OPTIONS "${SLMSIM_PETSC_INCLUDES}")
  # MPI ranks (src/slmsim/core/parallel.cpp: mpirun -np N slmsim run, docs/otm_solvers.md).
  set_source_files_properties(src/slmsim/core/parallel.cpp
    PROPERTIES COMPILE_DEFINITIONS SLMSIM_WITH_MPI COMPILE_OPTIONS "${SLMSIM_PETSC_INCLUDES}")
  target_link_libraries(slmsim_lib PRIVATE $<LINK_ONLY:PkgConfig::PETSC> $<LINK_ONLY:PkgConfig::SLMSIM_MPI>)
  message(STATUS "PETSc ${PETSC_VERSION}: OTM linear_solver.backend = \"petsc\" available")
endif()

# Precompiled headers: most of a translation unit's compile time is spent parsing the standard
# library, Eigen (dense and sparse), fmt and spdlog. Precompiling them once per target cuts the
# CPU time of a clean build by about a quarter (measured on 12 library files: 89 s -> 64 s).
option(SLMSIM_PCH "Precompile the heavy third-party headers" ON)
set(SLMSIM_PCH_HEADERS <algorithm> <array> <chrono> <cmath> <cstdint> <filesystem> <fstream>
  <functional> <iostream> <map> <memory> <optional> <sstream> <string> <unordered_map> <variant>
  <vector> <Eigen/Dense> <Eigen/Sparse> <fmt/format.h> <spdlog/spdlog.h>)
if(SLMSIM_PCH)
  # toml++ (compiled mode, Debian's shared library: declarations only) is included by about half of
  # the library's files through io/toml_reader.hpp and io/summary.hpp: about 1 s of CPU each.
  target_precompile_headers(slmsim_lib PRIVATE ${SLMSIM_PCH_HEADERS} <toml++/toml.h>)
  # The PETSc files are compiled with their own include paths and definitions.
  set_source_files_properties(src/slmsim/otm/linear_solver.cpp src/slmsim/otm/linear_solver_petsc.cpp
    src/slmsim/core/parallel.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endif()

add_executable(slmsim app/main.cpp)
target_link_libraries(slmsim PRIVATE slmsim::slmsim CLI11::CLI11 tomlplusplus::tomlplusplus slmsim_warnings)

# The Python module `import slmsim` (pybind11 from Debian: pybind11-dev, python3-dev; docs/python.md),
# built into build/<preset>/python/. The static library is then compiled as position-independent code
# (a shared module links it); measured on the DEM step benchmark: docs/python.md.
if(EXISTS /usr/bin/python3 AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3)  # Debian's python3 (numpy, matplotlib, VTK), not a PATH shim
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
find_package(pybind11 CONFIG QUIET)
option(SLMSIM_PYTHON_MODULE "Build the Python module (pybind11)" ${pybind11_FOUND})
if(SLMSIM_PYTHON_MODULE)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "SLMSIM_PYTHON_MODULE=ON needs pybind11: apt-get install pybind11-dev python3-dev")
  endif()
  set_target_properties(slmsim_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
  pybind11_add_module(slmsim_python MODULE python/slmsim_module.cpp)
  set_target_properties(slmsim_python PROPERTIES OUTPUT_NAME slmsim
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
  target_link_libraries(slmsim_python PRIVATE slmsim::slmsim tomlplusplus::tomlplusplus)
  message(STATUS "Python module: ${CMAKE_BINARY_DIR}/python (PYTHONPATH)")
endif()

if(SLMSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SLMSIM_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
if(SLMSIM_FUZZ)
  add_subdirectory(fuzz)
endif()
