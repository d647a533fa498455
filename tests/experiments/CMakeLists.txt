foresight_add_test(test_experiments cli_test.cpp bad_input_test.cpp runner_test.cpp layering_test.cpp summary_test.cpp
                   track_test.cpp studies_test.cpp tools_test.cpp limits_test.cpp
                   LIBS foresight::experiments)
target_include_directories(test_experiments PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(test_experiments foresight)
