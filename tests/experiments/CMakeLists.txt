foresight_add_test(test_experiments cli_test.cpp bad_input_test.cpp runner_test.cpp layering_test.cpp summary_test.cpp
                   statistics_test.cpp baseline_test.cpp track_test.cpp studies_test.cpp tools_test.cpp engine_test.cpp
                   report_test.cpp browser_test.cpp limits_test.cpp episode_test.cpp
                   LIBS foresight::experiments SQLite::SQLite3)
target_include_directories(test_experiments PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(PNG REQUIRED)
target_link_libraries(test_experiments PRIVATE PNG::PNG)
add_dependencies(test_experiments foresight)
