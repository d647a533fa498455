# An out-of-tree foresight plugin library (docs/plugins.md, "Out of the tree"):
# one estimator (alpha_beta) and one planner (greedy), their contract tests,
# and an experiment that runs them with the stock `foresight` program.
#
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/foresight/is/installed
#   cmake --build build && ctest --test-dir build
#   foresight run experiment.json --plugin build/liblab_plugin.so --out results/lab
cmake_minimum_required(VERSION 3.25)
project(lab_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(foresight REQUIRED)

# The plugin code, compiled once for the library and the tests.
add_library(lab_objects OBJECT alpha_beta.cpp greedy.cpp register.cpp)
set_target_properties(lab_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
# foresight::plugin: headers and definitions only; the program that loads the
# library provides foresight's code.
target_link_libraries(lab_objects PUBLIC foresight::plugin)
target_compile_options(lab_objects PRIVATE -Wall -Wextra -Wpedantic)

add_library(lab_plugin MODULE $<TARGET_OBJECTS:lab_objects>)
target_link_libraries(lab_plugin PRIVATE foresight::plugin)

# The tests link foresight's libraries (foresight::testing) and the objects.
enable_testing()
add_executable(lab_tests lab_test.cpp $<TARGET_OBJECTS:lab_objects>)
target_link_libraries(lab_tests PRIVATE foresight::testing GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(lab_tests)
