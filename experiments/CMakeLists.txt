# Reports and figures (docs/report.md): zlib for stored episodes, Cairo (libcairo2-dev) for PDF and PNG
# figures, cmark-gfm (libcmark-gfm-dev, libcmark-gfm-extensions-dev) for the report's Markdown.
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(CMARK REQUIRED IMPORTED_TARGET libcmark-gfm)
find_path(CMARK_GFM_HEADERS cmark-gfm.h PATH_SUFFIXES cmark-gfm REQUIRED)
# Plugin libraries (spec/plugin_loader.hpp): dlopen, and OpenSSL's libcrypto
# (libssl-dev) for the SHA-256 recorded with results.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# The folders are the pipeline (docs/architecture.md); includes between them go one way,
# checked by tests/experiments/layering_test.cpp.
add_library(foresight_experiments
  rows.cpp version.cpp
  spec/plugins.cpp spec/spec.cpp spec/plugin_loader.cpp
  episode/trial.cpp episode/episode.cpp
  episode/executor.cpp episode/metrics.cpp episode/trace.cpp episode/fallback.cpp episode/calibration.cpp
  results/sqlite.cpp results/recorder.cpp results/episode_store.cpp results/results_io.cpp results/tidy.cpp
  run/run.cpp
  analysis/statistics.cpp analysis/summary.cpp analysis/baseline.cpp
  analysis/format.cpp
  report/plot.cpp report/report.cpp report/render.cpp report/figure.cpp report/charts.cpp report/figures.cpp
  studies/track.cpp studies/tracking.cpp studies/pedestrians.cpp
  cli/commands.cpp cli/run_commands.cpp cli/results_commands.cpp cli/study_commands.cpp cli/trial_commands.cpp cli/tools.cpp cli/options.cpp cli/completion.cpp
  results/integrity.cpp)
add_library(foresight::experiments ALIAS foresight_experiments)
target_link_libraries(foresight_experiments
  PUBLIC foresight::core foresight::worlds foresight::estimators foresight::planners
         SQLite::SQLite3 Threads::Threads
  PRIVATE Boost::program_options ZLIB::ZLIB PkgConfig::CAIRO PkgConfig::CMARK OpenSSL::Crypto ${CMAKE_DL_LIBS}
          foresight_warnings)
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
# The plugin ABI's version header, public (spec/plugin.hpp includes it).
configure_file(spec/plugin_version.hpp.in ${PROJECT_BINARY_DIR}/include/experiments/spec/plugin_version.hpp @ONLY)
target_include_directories(foresight_experiments PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)

# The program: main() calls run_command_line. Every library goes in whole
# and its symbols are exported (ENABLE_EXPORTS: -rdynamic), so that a plugin
# library loaded at run time finds every function and vtable it needs here.
add_executable(foresight cli/program.cpp)
target_link_libraries(foresight PRIVATE foresight::experiments foresight_warnings)
# (CMake's WHOLE_ARCHIVE feature refuses a library that is also linked the
# usual way through the others' dependencies, so the linker flags are given.)
target_link_options(foresight PRIVATE "LINKER:--whole-archive"
  $<TARGET_FILE:foresight_experiments> $<TARGET_FILE:foresight_planners> $<TARGET_FILE:foresight_estimators>
  $<TARGET_FILE:foresight_worlds> $<TARGET_FILE:foresight_core> "LINKER:--no-whole-archive")
set_target_properties(foresight PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR} ENABLE_EXPORTS ON)
