add_library(foresight_core params.cpp input.cpp escape.cpp lock.cpp cleanup.cpp)
add_library(foresight::core ALIAS foresight_core)
target_include_directories(foresight_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(foresight_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Boost::boost
                      PRIVATE foresight_warnings)
