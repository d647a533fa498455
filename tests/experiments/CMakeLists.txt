foresight_add_test(test_experiments integrity_test.cpp cli_test.cpp bad_input_test.cpp runner_test.cpp layering_test.cpp summary_test.cpp
                   statistics_test.cpp baseline_test.cpp track_test.cpp studies_test.cpp tools_test.cpp engine_test.cpp
                   report_test.cpp browser_test.cpp limits_test.cpp figure_test.cpp cli_conventions_test.cpp
                   episode_test.cpp
                   LIBS foresight::experiments SQLite::SQLite3 ZLIB::ZLIB)
target_include_directories(test_experiments PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(PNG REQUIRED)
target_link_libraries(test_experiments PRIVATE PNG::PNG)
add_dependencies(test_experiments foresight)

# docs/analysis.md's code, run: python3 with pandas and matplotlib (Debian's
# python3-pandas, python3-matplotlib; tests/packages.txt). Skipped (77) with a
# message when pandas is missing.
# Debian's interpreter first (its python3-pandas), before any other python3 on PATH.
find_program(FORESIGHT_PYTHON3 NAMES python3 HINTS /usr/bin)
if(FORESIGHT_PYTHON3)
  add_test(NAME docs_analysis
           COMMAND ${FORESIGHT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/analysis_doc.py ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE:foresight> ${CMAKE_CURRENT_BINARY_DIR}/analysis_doc)
  set_tests_properties(docs_analysis PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
else()
  message(STATUS "python3 not found: the docs_analysis test (docs/analysis.md's code) is not added")
endif()
