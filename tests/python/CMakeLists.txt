# The Python module's tests (unittest; NumPy and pandas from Debian).
add_test(NAME Python.Module
         COMMAND ${Python3_EXECUTABLE} -m unittest -v test_foresight
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(Python.Module PROPERTIES
                     ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:foresight_python>;PYTHONDONTWRITEBYTECODE=1"
                     TIMEOUT 600)
