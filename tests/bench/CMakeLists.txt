# tests/bench: Google Benchmarks (docs/performance.md). Every speed claim of
# docs/performance.md comes from this program:
#   build-perf/tests/bench/foresight_bench --benchmark_filter=... --benchmark_repetitions=3
find_package(benchmark REQUIRED)

add_executable(foresight_bench astar_bench.cpp planning_step_bench.cpp grid_planners_bench.cpp scen_bench.cpp pool_bench.cpp
               ompl_bench.cpp filter_bench.cpp summary_bench.cpp)
target_link_libraries(foresight_bench PRIVATE foresight::experiments benchmark::benchmark_main
                      foresight_warnings)
target_compile_definitions(foresight_bench PRIVATE FORESIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# ompl_bench.cpp calls OMPL directly too (as system headers: they are not -Werror clean).
target_include_directories(foresight_bench SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(foresight_bench PRIVATE ${OMPL_LIBRARIES})
