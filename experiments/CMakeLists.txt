# Reports and figures (docs/report.md): zlib for stored episodes, Cairo (libcairo2-dev) for PDF and PNG
# figures, cmark-gfm (libcmark-gfm-dev, libcmark-gfm-extensions-dev) for the report's Markdown.
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(CMARK REQUIRED IMPORTED_TARGET libcmark-gfm)
find_path(CMARK_GFM_HEADERS cmark-gfm.h PATH_SUFFIXES cmark-gfm REQUIRED)
# The folders are the pipeline (docs/architecture.md); includes between them go one way,
# checked by tests/experiments/layering_test.cpp.
add_library(foresight_experiments
  rows.cpp version.cpp
  spec/plugins.cpp spec/spec.cpp
  episode/trial.cpp episode/episode.cpp
  episode/executor.cpp episode/metrics.cpp episode/trace.cpp episode/fallback.cpp episode/calibration.cpp
  results/sqlite.cpp results/recorder.cpp results/episode_store.cpp results/results_io.cpp results/tidy.cpp
  run/run.cpp
  analysis/statistics.cpp analysis/summary.cpp analysis/baseline.cpp
  analysis/format.cpp
  report/plot.cpp report/report.cpp report/render.cpp report/figure.cpp report/charts.cpp report/figures.cpp
  studies/track.cpp studies/tracking.cpp studies/pedestrians.cpp
  cli/tools.cpp cli/options.cpp cli/completion.cpp
  results/integrity.cpp)
add_library(foresight::experiments ALIAS foresight_experiments)
target_link_libraries(foresight_experiments
  PUBLIC foresight::core foresight::worlds foresight::estimators foresight::planners
         SQLite::SQLite3 Threads::Threads
  PRIVATE Boost::program_options ZLIB::ZLIB PkgConfig::CAIRO PkgConfig::CMARK foresight_warnings)
target_include_directories(foresight_experiments SYSTEM PRIVATE ${CMARK_GFM_HEADERS})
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
