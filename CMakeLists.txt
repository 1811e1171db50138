cmake_minimum_required(VERSION 3.25)
project(smap VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "The stochastic map of Smith, Self & Cheeseman against the full batch optimum")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SMAP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SMAP_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(SMAP_BUILD_PYTHON "Build the smap Python module (pybind11) when pybind11 is found" ON)
option(SMAP_BUILD_FUZZERS "Build the libFuzzer targets of fuzz/ (Clang only)" OFF)
# Under the sanitizers (the asan preset), instrument the Jacobian catalogue and the paper
# studies (check-jacobians, paper-figures, paper-claims, montecarlo) too. They read no
# user file but a graph for check-jacobians and are a quarter of the instrumented build;
# the CI subset (scripts/quickstart, SANITIZE=subset) turns this off: docs/RELIABILITY.md.
option(SMAP_SANITIZE_TOOLS "Instrument the Jacobian catalogue and the paper studies too" ON)

find_program(SMAP_CCACHE ccache)
if(SMAP_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${SMAP_CCACHE})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)  # also defines SuiteSparse::CHOLMOD
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only Boost.Math (chi-square quantiles)
include(cmake/StaticCli.cmake)

# The BLAS of CHOLMOD's supernodal factorisation, i.e. of every batch iteration (bench/
# RESULTS.md "The BLAS"): Debian's libceres names ATLAS' libf77blas.so.3 among its own
# libraries, and the dynamic linker binds CHOLMOD's dgemm_, dsyrk_, dtrsm_ to the first
# loaded object that defines them, so ATLAS wins over the libblas.so.3 alternative (OpenBLAS
# once libopenblas0-pthread is installed). Every executable and module of ours names
# libblas.so.3 ahead of its other libraries, which puts the alternative first in the lookup
# order (`smap --version` says which BLAS a run binds to).
option(SMAP_BLAS_FIRST "Bind CHOLMOD's BLAS calls to the libblas.so.3 alternative" ON)
if(SMAP_BLAS_FIRST)
  find_library(SMAP_BLAS_LIBRARY NAMES libblas.so.3)
  if(SMAP_BLAS_LIBRARY)
    # Not for a target that links OpenBLAS statically (cmake/StaticCli.cmake).
    set(_smap_shared_blas "$<NOT:$<BOOL:$<TARGET_PROPERTY:SMAP_STATIC_DEPENDENCIES>>>")
    add_link_options("$<${_smap_shared_blas}:-Wl$<COMMA>--push-state$<COMMA>--no-as-needed>"
                     "$<${_smap_shared_blas}:${SMAP_BLAS_LIBRARY}>"
                     "$<${_smap_shared_blas}:-Wl$<COMMA>--pop-state>")
  else()
    message(STATUS "libblas.so.3 not found: CHOLMOD's BLAS is whatever libceres brings")
  endif()
endif()

# Warnings for our own targets only (not for the dependencies' headers).
add_library(smap_warnings INTERFACE)
target_compile_options(smap_warnings INTERFACE -Wall -Wextra -Wpedantic)

include(GNUInstallDirs)
set(SMAP_INCLUDE_INSTALL_DIR ${CMAKE_INSTALL_INCLUDEDIR}/smap)
# Every header is included as "smap/<folder>/<header>.h", in the tree exactly as by an
# installed consumer (<smap/datasets/io.h>), so that smap's folder names never collide with
# a user's: in the build tree, include/smap is a link to the source tree.
set(SMAP_BUILD_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${SMAP_BUILD_INCLUDE_DIR})
file(CREATE_LINK ${PROJECT_SOURCE_DIR} ${SMAP_BUILD_INCLUDE_DIR}/smap SYMBOLIC)

add_subdirectory(geometry)
add_subdirectory(datasets)
add_subdirectory(stochastic_map)
add_subdirectory(batch_ls)
add_subdirectory(compare)
add_subdirectory(examples)
if(SMAP_BUILD_PYTHON)
  # The module is for the Python that has numpy (and pytest for the tests): Debian's
  # /usr/bin/python3 unless Python_EXECUTABLE says otherwise.
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "python3 the smap module is built for")
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.10 CONFIG QUIET)
  if(pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "pybind11 not found (Debian: pybind11-dev): no Python module")
  endif()
endif()
if(SMAP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

if(SMAP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SMAP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Exported package: find_package(smap) gives smap::geometry, smap::datasets, ...
include(CMakePackageConfigHelpers)
install(EXPORT smapTargets NAMESPACE smap:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smap)
configure_package_config_file(cmake/smapConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/smapConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smap)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/smapConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/smapConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/smapConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smap)
