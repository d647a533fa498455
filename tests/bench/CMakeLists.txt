# tests/bench: Google Benchmarks (DESIGN.md §3, Speed). Every speed claim of
# docs/performance.md comes from this program:
#   build-perf/tests/bench/foresight_bench --benchmark_filter=... --benchmark_repetitions=3
find_package(benchmark REQUIRED)

add_executable(foresight_bench astar_bench.cpp planning_step_bench.cpp grid_planners_bench.cpp scen_bench.cpp)
target_link_libraries(foresight_bench PRIVATE foresight::experiments benchmark::benchmark_main
                      foresight_warnings)
target_compile_definitions(foresight_bench PRIVATE FORESIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
