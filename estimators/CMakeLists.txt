# Every .cpp of this folder: a new estimator adds its own files and one
# registration line (register_plugins, simple.cpp), no edit here.
file(GLOB foresight_estimators_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(foresight_estimators ${foresight_estimators_sources})
add_library(foresight::estimators ALIAS foresight_estimators)
target_link_libraries(foresight_estimators PUBLIC foresight::core PRIVATE foresight_warnings)
