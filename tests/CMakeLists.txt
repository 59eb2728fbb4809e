find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per module folder of tests/ (mirroring lib/ and cli/): every *_test.cc in it.
function(qtune_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc")
  if(NOT sources)
    return()
  endif()
  set(target qtune_test_${folder})
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main qtune_build_flags)
  target_compile_definitions(${target} PRIVATE
    QTUNE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    QTUNE_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "QTUNE_DATA_DIR=${PROJECT_SOURCE_DIR}/data")
endfunction()

qtune_test_folder(core qtune::core)
qtune_test_folder(json qtune::json)
qtune_test_folder(ode qtune::ode)
qtune_test_folder(model qtune::model)
qtune_test_folder(control qtune::control)
qtune_test_folder(sim qtune::sim qtune::io)
qtune_test_folder(io qtune::io)
qtune_test_folder(published qtune::io)
qtune_test_folder(opt qtune::opt)
qtune_test_folder(stats qtune::stats)
qtune_test_folder(problems qtune::problems qtune::solvers)  # reproduction_test tunes with qtune's optimizers
if(TARGET qtune_solvers)
  qtune_test_folder(solvers qtune::solvers qtune::problems)
endif()
find_package(SQLite3 REQUIRED)  # the store tests make databases of their own
qtune_test_folder(study qtune::study qtune::problems qtune::solvers qtune::io SQLite::SQLite3)
add_subdirectory(cli)
add_subdirectory(figures)  # scripts/figures.sh end to end (python3-matplotlib)

# The installed package: cmake --install, then an example study built against it (examples/custom_study). In a
# sanitizer build the installed libraries are instrumented, so the example is compiled with the same flags.
list(JOIN QTUNE_SANITIZE_FLAGS " " _example_flags)
add_test(NAME Install.ExampleBuildsAgainstTheInstalledPackage
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 "${_example_flags}")
set_tests_properties(Install.ExampleBuildsAgainstTheInstalledPackage PROPERTIES TIMEOUT 600)
