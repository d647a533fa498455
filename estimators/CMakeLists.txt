add_library(foresight_estimators models.cpp filter.cpp simple.cpp)
add_library(foresight::estimators ALIAS foresight_estimators)
target_link_libraries(foresight_estimators PUBLIC foresight::core PRIVATE foresight_warnings)
