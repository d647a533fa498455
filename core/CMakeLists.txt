add_library(foresight_core params.cpp input.cpp escape.cpp lock.cpp cleanup.cpp)
add_library(foresight::core ALIAS foresight_core)
# The include root: the source root here, include/foresight/ once installed
# (#include "core/error.hpp" either way).
target_include_directories(foresight_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                 $<INSTALL_INTERFACE:include/foresight>)
target_link_libraries(foresight_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Boost::boost
                      PRIVATE foresight_warnings)
