# The Python module `foresight` (docs/python.md), built when pybind11 is found.
# NO_EXTRAS: no link-time optimisation or stripping, as for the rest of the tree.
pybind11_add_module(foresight_python MODULE NO_EXTRAS foresight_python.cpp)
set_target_properties(foresight_python PROPERTIES OUTPUT_NAME foresight
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(foresight_python PRIVATE foresight::experiments foresight_warnings)
