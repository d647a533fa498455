# Plugin libraries loaded by the program (docs/plugins.md): the example's
# plugin built in-tree, three libraries that must be refused, the tests that
# load them (plugin_test.cpp), and the installed-package consumer test.
set(LAB ${PROJECT_SOURCE_DIR}/examples/plugin)
function(foresight_test_module name)
  add_library(${name} MODULE ${ARGN})
  target_link_libraries(${name} PRIVATE foresight::plugin foresight_warnings)
  target_include_directories(${name} PRIVATE ${LAB})
  set_target_properties(${name} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()
foresight_test_module(lab_plugin ${LAB}/alpha_beta.cpp ${LAB}/greedy.cpp ${LAB}/register.cpp)
foresight_test_module(wrong_abi_plugin wrong_abi.cpp)
foresight_test_module(not_a_plugin not_a_plugin.cpp)
foresight_test_module(duplicate_plugin duplicate.cpp)

foresight_add_test(test_plugins plugin_test.cpp LIBS foresight::experiments SQLite::SQLite3)
target_include_directories(test_plugins PRIVATE ${PROJECT_SOURCE_DIR}/tests/experiments)
target_compile_definitions(test_plugins PRIVATE
  LAB_PLUGIN="$<TARGET_FILE:lab_plugin>" WRONG_ABI_PLUGIN="$<TARGET_FILE:wrong_abi_plugin>"
  NOT_A_PLUGIN="$<TARGET_FILE:not_a_plugin>" DUPLICATE_PLUGIN="$<TARGET_FILE:duplicate_plugin>")
add_dependencies(test_plugins foresight lab_plugin wrong_abi_plugin not_a_plugin duplicate_plugin)

# The example's own tests (the planner and estimator contracts through
# foresight::testing, and its known answer), built in-tree as well so that a
# change to a contract is tried on the example at once.
foresight_add_test(test_lab_plugin ${LAB}/lab_test.cpp ${LAB}/alpha_beta.cpp ${LAB}/greedy.cpp
                   ${LAB}/register.cpp LIBS foresight::testing)
target_include_directories(test_lab_plugin PRIVATE ${LAB})

# An estimator added in-tree as docs/plugins.md says (its files, one
# registration line, its test) on a copy of the tree: configure, build
# test_estimators, run the contract against it (a few minutes).
add_test(NAME InTree.AnEstimatorAddedAsTheDocsSay
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/in_tree_test.sh ${PROJECT_SOURCE_DIR} ${LAB}
                 ${CMAKE_CURRENT_BINARY_DIR}/in_tree)
set_tests_properties(InTree.AnEstimatorAddedAsTheDocsSay PROPERTIES TIMEOUT 1800)

# Installs this build into a scratch prefix, builds examples/plugin against
# it (find_package(foresight)), runs its tests and its experiment with the
# installed program (about a minute).
add_test(NAME Install.ExamplePluginAgainstTheInstalledPackage
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${PROJECT_BINARY_DIR} ${LAB}
                 ${CMAKE_CURRENT_BINARY_DIR}/consumer)
set_tests_properties(Install.ExamplePluginAgainstTheInstalledPackage PROPERTIES TIMEOUT 900)
