add_library(foresight_planners risk.cpp risk_models.cpp astar.cpp spacetime_astar.cpp sipp.cpp dstar_lite.cpp register.cpp)
add_library(foresight::planners ALIAS foresight_planners)
target_link_libraries(foresight_planners PUBLIC foresight::core PRIVATE foresight_warnings)
