foresight_add_test(test_core params_test.cpp grid_test.cpp input_test.cpp chi2_test.cpp LIBS foresight::core)
