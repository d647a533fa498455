# tests/estimators
foresight_add_test(test_estimators sigma_points_test.cpp ukf_test.cpp nees_test.cpp
                   contract_test.cpp filters_test.cpp stress_test.cpp wall_test.cpp
                   LIBS foresight::estimators foresight::worlds)
