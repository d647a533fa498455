# tests/worlds
foresight_add_test(test_worlds bounce_test.cpp random_grid_test.cpp sensor_test.cpp map_file_test.cpp
                   range_bearing_test.cpp replay_test.cpp contract_test.cpp
                   LIBS foresight::worlds)
