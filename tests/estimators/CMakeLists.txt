# tests/estimators: every *_test.cpp here (a new estimator's test needs no edit).
file(GLOB foresight_estimator_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foresight_add_test(test_estimators ${foresight_estimator_tests}
                   LIBS foresight::estimators foresight::worlds)
