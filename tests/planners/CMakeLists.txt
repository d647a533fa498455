foresight_add_test(test_planners astar_test.cpp risk_test.cpp contract_test.cpp timed_test.cpp
                   probability_test.cpp risk_planners_test.cpp
                   dstar_lite_test.cpp limits_test.cpp jps_test.cpp wait_test.cpp LIBS foresight::planners
                   foresight::worlds)
foresight_add_test(test_ompl ompl_test.cpp LIBS foresight::planners)
