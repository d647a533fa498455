add_library(foresight_planners risk.cpp risk_models.cpp astar.cpp cost_astar.cpp risk_bounded.cpp jps.cpp spacetime_astar.cpp sipp.cpp dstar_lite.cpp
            ompl_params.cpp ompl_planner.cpp register.cpp)
add_library(foresight::planners ALIAS foresight_planners)
target_link_libraries(foresight_planners PUBLIC foresight::core PRIVATE foresight_warnings
                      ${OMPL_LIBRARIES} fcl)
# OMPL's headers are not -Werror clean: include them as system headers.
target_include_directories(foresight_planners SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
