find_package(GTest REQUIRED)
include(GoogleTest)

# foresight_add_test(NAME SOURCES... [LIBS libs...]): one GoogleTest program,
# its cases registered with ctest one by one.
function(foresight_add_test name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock GTest::gtest_main
                        foresight_warnings)
  target_compile_definitions(${name} PRIVATE
    FORESIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FORESIGHT_BINARY="$<TARGET_FILE:foresight>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

add_subdirectory(core)
add_subdirectory(worlds)
add_subdirectory(estimators)
add_subdirectory(planners)
add_subdirectory(experiments)
add_subdirectory(fuzz)
# The Slurm cluster test runs in the main tree only (it tests the program's
# shards and merge under a scheduler, not memory safety).
if(NOT FORESIGHT_SANITIZE)
  add_subdirectory(slurm)
  # Plugin libraries loaded at run time and the installed-package consumer
  # test: the main tree only (an ASan program and a plain module do not mix).
  add_subdirectory(plugins)
endif()
if(TARGET foresight_python)
  add_subdirectory(python)
endif()
if(FORESIGHT_BENCHMARKS)
  add_subdirectory(bench)
endif()
