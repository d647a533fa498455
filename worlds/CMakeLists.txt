add_library(foresight_worlds world.cpp axis_bounce.cpp random_grid.cpp gaussian_sensor.cpp)
add_library(foresight::worlds ALIAS foresight_worlds)
target_link_libraries(foresight_worlds PUBLIC foresight::core PRIVATE foresight_warnings)
