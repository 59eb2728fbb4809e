# Command-line tests: run the qtune executable and check exit codes and messages.
add_executable(qtune_test_cli cli_test.cc)
target_link_libraries(qtune_test_cli PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
                      qtune::problems qtune_build_flags)  # problems: the metric names objectives may use
# The example plug-in (examples/pd_plugin), built here as a user builds it: qtune_add_plugin, no qtune library.
qtune_add_plugin(qtune_example_pd_plugin ${PROJECT_SOURCE_DIR}/examples/pd_plugin/pd_plugin.cc)
target_compile_definitions(qtune_test_cli PRIVATE
  QTUNE_EXE="$<TARGET_FILE:qtune>"
  QTUNE_EXAMPLE_PLUGIN="$<TARGET_FILE:qtune_example_pd_plugin>"
  QTUNE_EXAMPLE_PLUGIN_DIR="${PROJECT_SOURCE_DIR}/examples/pd_plugin"
  QTUNE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  QTUNE_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
add_dependencies(qtune_test_cli qtune qtune_example_pd_plugin)
gtest_discover_tests(qtune_test_cli DISCOVERY_TIMEOUT 60
                     PROPERTIES ENVIRONMENT "QTUNE_DATA_DIR=${PROJECT_SOURCE_DIR}/data")

# qtune study as a user runs it: kill -9 and resume, shards, MPI ranks, bad input (reads the databases directly).
find_package(SQLite3 REQUIRED)
add_executable(qtune_test_study_cli study_cli_test.cc)
target_link_libraries(qtune_test_study_cli PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
                      SQLite::SQLite3 qtune_build_flags)
target_compile_definitions(qtune_test_study_cli PRIVATE QTUNE_EXE="$<TARGET_FILE:qtune>"
                           QTUNE_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
if(QTUNE_HAVE_MPI AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(qtune_test_study_cli PRIVATE QTUNE_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
add_dependencies(qtune_test_study_cli qtune)
gtest_discover_tests(qtune_test_study_cli DISCOVERY_TIMEOUT 60
                     PROPERTIES ENVIRONMENT "QTUNE_DATA_DIR=${PROJECT_SOURCE_DIR}/data" TIMEOUT 300)

# Properties of single discovered tests (labels, environment): read after the tests of every directory, these last.
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${PROJECT_SOURCE_DIR}/tests/ctest_properties.cmake)
