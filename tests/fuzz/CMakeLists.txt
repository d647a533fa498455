# Fuzz targets, one per parser (docs/reliability.md). With FORESIGHT_FUZZ
# they are libFuzzer programs; otherwise replay.cpp feeds them files. Either
# way ctest runs each over its corpus tests/fuzz/corpus/NAME (seeds and the
# inputs that once crashed), so the findings stay regression tests.
set(FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
function(foresight_add_fuzz name)
  add_executable(fuzz_${name} ${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE foresight::experiments foresight_warnings)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  if(FORESIGHT_FUZZ)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    add_test(NAME fuzz_corpus_${name} COMMAND fuzz_${name} -runs=0 ${FUZZ_CORPUS}/${name})
  else()
    target_sources(fuzz_${name} PRIVATE replay.cpp)
    add_test(NAME fuzz_corpus_${name} COMMAND fuzz_${name} ${FUZZ_CORPUS}/${name})
  endif()
  set_tests_properties(fuzz_corpus_${name} PROPERTIES TIMEOUT 600)
endfunction()

foresight_add_fuzz(experiment)
foresight_add_fuzz(movingai_map)
foresight_add_fuzz(scenario)
foresight_add_fuzz(ros_map)
foresight_add_fuzz(measurements)
foresight_add_fuzz(merge)
foresight_add_fuzz(report)
target_link_libraries(fuzz_report PRIVATE SQLite::SQLite3)
