find_package(yaml-cpp REQUIRED)
find_package(PNG REQUIRED)

add_library(foresight_worlds world.cpp axis_bounce.cpp random_grid.cpp gaussian_sensor.cpp
            map_file.cpp map_world.cpp range_bearing_sensor.cpp replay.cpp)
add_library(foresight::worlds ALIAS foresight_worlds)
target_link_libraries(foresight_worlds PUBLIC foresight::core PRIVATE yaml-cpp PNG::PNG foresight_warnings)
