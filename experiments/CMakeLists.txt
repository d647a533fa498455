# Reports and figures (docs/report.md): zlib for stored episodes, Cairo (libcairo2-dev) for PNG figures.
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# The folders are the pipeline (docs/architecture.md); includes between them go one way,
# checked by tests/experiments/layering_test.cpp.
add_library(foresight_experiments
  rows.cpp version.cpp
  spec/plugins.cpp spec/spec.cpp
  episode/trial.cpp episode/episode.cpp
  results/sqlite.cpp results/recorder.cpp results/episode_store.cpp results/results_io.cpp
  run/run.cpp
  analysis/statistics.cpp analysis/summary.cpp analysis/baseline.cpp
  report/plot.cpp report/report.cpp report/render.cpp
  studies/track.cpp studies/tracking.cpp studies/pedestrians.cpp
  cli/tools.cpp)
add_library(foresight::experiments ALIAS foresight_experiments)
target_link_libraries(foresight_experiments
  PUBLIC foresight::core foresight::worlds foresight::estimators foresight::planners
         SQLite::SQLite3 Threads::Threads
  PRIVATE Boost::program_options ZLIB::ZLIB PkgConfig::CAIRO foresight_warnings)
# The version recorded with results: project version and `git describe`, refreshed at every build.
add_custom_target(foresight_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${PROJECT_BINARY_DIR}/generated/foresight_version.hpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/generated/foresight_version.hpp
  COMMENT "foresight version")
add_dependencies(foresight_experiments foresight_version)
target_include_directories(foresight_experiments PRIVATE ${PROJECT_BINARY_DIR}/generated)

add_executable(foresight cli/main.cpp)
target_link_libraries(foresight PRIVATE foresight::experiments Boost::program_options foresight_warnings)
set_target_properties(foresight PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
