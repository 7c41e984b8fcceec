cmake_minimum_required(VERSION 3.20)
project(qsc VERSION 0.1.0 LANGUAGES CXX C)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(QSC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(QSC_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ON)
option(QSC_BUILD_FUZZERS "Build the libFuzzer harnesses (clang; see tools/fuzz)" OFF)
option(QSC_BUILD_PYTHON "Build the Python module qsc when pybind11 is found" ON)
option(QSC_WITH_MPI "Build the distributed fixed points over MPI when MPI is found" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)

# Debian's interpreter first: a python3 earlier on the PATH (pyenv, a venv) may not see the Debian
# packages (python3-pybind11, python3-numpy, python3-jsonschema) that tools/setup installs.
find_program(QSC_SYSTEM_PYTHON3 python3 HINTS /usr/bin)
if(QSC_BUILD_PYTHON)
  # The module links the static libraries into a shared object.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS graph)
find_package(CGAL REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GMPXX REQUIRED IMPORTED_TARGET gmpxx gmp)
if(QSC_WITH_MPI)
  find_package(MPI COMPONENTS C)
endif()

add_subdirectory(runtime)
add_subdirectory(synth)
add_subdirectory(examples)
add_subdirectory(fuzz)
if(QSC_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(QSC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

if(QSC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_test(NAME Examples.SynthesizeInCode
           COMMAND synthesize_in_code ${PROJECT_SOURCE_DIR}/specs/canon_unstable.json)
  set_tests_properties(Examples.SynthesizeInCode PROPERTIES PASS_REGULAR_EXPRESSION "certified: true")
endif()

install(EXPORT qscTargets NAMESPACE qsc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qsc)
configure_package_config_file(cmake/qscConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/qscConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qsc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/qscConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/qscConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/qscConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qsc)

# cpack -G DEB: qsc_<version>_amd64.deb with both commands, the libraries and headers, the CMake
# package and the Python module, under /usr.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME qsc)
set(CPACK_PACKAGE_CONTACT "qsc developers <qsc@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "exact symbolic control under given input and output quantization")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# What the headers and the CMake package need (find_package(qsc)), and the Python module.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libcgal-dev, libeigen3-dev, libboost-graph-dev, nlohmann-json3-dev, libcli11-dev, libgmp-dev, libmpfr-dev, python3, python3-numpy")
include(CPack)
