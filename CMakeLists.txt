cmake_minimum_required(VERSION 3.25)
project(foresight VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Planning paths on grids among moving obstacles")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(FORESIGHT_TOP_LEVEL ON)
else()
  set(FORESIGHT_TOP_LEVEL OFF)
endif()
option(FORESIGHT_TESTS "Build the tests" ${FORESIGHT_TOP_LEVEL})
option(FORESIGHT_BENCHMARKS "Build the Google Benchmarks" ${FORESIGHT_TOP_LEVEL})
option(FORESIGHT_PYTHON "Build the Python module when pybind11 is found (docs/python.md)" ON)
option(FORESIGHT_WERROR "Treat warnings as errors (CI)" OFF)
# docs/reliability.md: AddressSanitizer + UndefinedBehaviorSanitizer on every
# target; FORESIGHT_FUZZ (clang) adds libFuzzer coverage to them and links the
# targets of tests/fuzz with libFuzzer, so one tree serves both.
option(FORESIGHT_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(FORESIGHT_FUZZ "Build the libFuzzer targets (clang, implies FORESIGHT_SANITIZE)" OFF)
if(FORESIGHT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FORESIGHT_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  set(FORESIGHT_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(FORESIGHT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
# OMPL 1.5 (libompl-dev) sets OMPL_INCLUDE_DIRS / OMPL_LIBRARIES; FCL 0.7 (libfcl-dev) the target fcl.
find_package(ompl REQUIRED)
find_package(fcl REQUIRED)

# Warnings for every target of ours.
add_library(foresight_warnings INTERFACE)
# -Wno-restrict: GCC 12 false positives inside std::string (GCC PR 105651).
target_compile_options(foresight_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
                       $<$<BOOL:${FORESIGHT_WERROR}>:-Werror>)

# The Python module (python/, docs/python.md): pybind11-dev and python3-dev,
# which experiments/setup.sh installs. Found before the libraries: they are
# then built as position-independent code, to be linked into the module. Not
# in the sanitizer tree: an ASan module cannot load into a plain python3.
set(FORESIGHT_BUILD_PYTHON OFF)
if(FORESIGHT_PYTHON AND NOT FORESIGHT_SANITIZE)
  # Debian's python3 (with python3-numpy and python3-pandas from apt) unless told otherwise.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(Python3_FOUND AND pybind11_FOUND)
    set(FORESIGHT_BUILD_PYTHON ON)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  else()
    message(STATUS "foresight: pybind11 or the Python 3 headers not found, so the Python module "
                   "is not built (apt-get install pybind11-dev python3-dev)")
  endif()
endif()

add_subdirectory(core)
add_subdirectory(worlds)
add_subdirectory(estimators)
add_subdirectory(planners)
add_subdirectory(experiments)
if(FORESIGHT_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# What a plugin library compiles with (experiments/spec/plugin.hpp): the
# headers and their header-only dependencies, no foresight code (the program
# that loads the library has it all, exported): foresight::plugin.
add_library(foresight_plugin INTERFACE)
add_library(foresight::plugin ALIAS foresight_plugin)
target_include_directories(foresight_plugin INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:include/foresight>)
target_link_libraries(foresight_plugin INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json Boost::boost)
target_compile_features(foresight_plugin INTERFACE cxx_std_20)

# The contract suites as a library for plugins' own tests (testing/*.hpp,
# GoogleTest): foresight::testing.
find_package(GTest)
if(GTest_FOUND)
  add_library(foresight_testing INTERFACE)
  add_library(foresight::testing ALIAS foresight_testing)
  target_link_libraries(foresight_testing INTERFACE foresight::experiments GTest::gtest)
endif()

# The installed package (docs/plugins.md, "Out of the tree"): headers under
# include/foresight/ (#include "core/error.hpp" as in the tree), the static
# libraries, the program, and lib/cmake/foresight/foresightConfig.cmake with
# the targets foresight::core, ::worlds, ::estimators, ::planners,
# ::experiments and ::testing. examples/plugin builds against it (CI does, in
# tests/install/consumer_test.sh).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(FORESIGHT_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/foresight)
set(FORESIGHT_INSTALL_BINDIR ${CMAKE_INSTALL_BINDIR})
set(FORESIGHT_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/foresight)
foreach(part core worlds estimators planners experiments warnings plugin)
  set_target_properties(foresight_${part} PROPERTIES EXPORT_NAME ${part})
endforeach()
set(FORESIGHT_EXPORTED foresight_core foresight_worlds foresight_estimators foresight_planners
    foresight_experiments foresight_warnings foresight_plugin)
if(TARGET foresight_testing)
  set_target_properties(foresight_testing PROPERTIES EXPORT_NAME testing)
  list(APPEND FORESIGHT_EXPORTED foresight_testing)
endif()
install(TARGETS ${FORESIGHT_EXPORTED} EXPORT foresightTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${FORESIGHT_INSTALL_INCLUDEDIR})
install(TARGETS foresight RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY core worlds estimators planners experiments testing
        DESTINATION ${FORESIGHT_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/include/experiments/spec/plugin_version.hpp
        DESTINATION ${FORESIGHT_INSTALL_INCLUDEDIR}/experiments/spec)
install(EXPORT foresightTargets NAMESPACE foresight:: DESTINATION ${FORESIGHT_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/foresightConfig.cmake.in ${PROJECT_BINARY_DIR}/foresightConfig.cmake
  INSTALL_DESTINATION ${FORESIGHT_INSTALL_CMAKEDIR}
  PATH_VARS FORESIGHT_INSTALL_INCLUDEDIR FORESIGHT_INSTALL_BINDIR)
# The plugin ABI is checked exactly (spec/plugin.hpp); the package promises no more than its version.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/foresightConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY ExactVersion)
install(FILES ${PROJECT_BINARY_DIR}/foresightConfig.cmake ${PROJECT_BINARY_DIR}/foresightConfigVersion.cmake
        DESTINATION ${FORESIGHT_INSTALL_CMAKEDIR})

if(FORESIGHT_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
