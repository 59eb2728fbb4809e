# Google Benchmark suites. Run: build/bench/qtune_bench (see bench/README.md for the recorded figures).
add_executable(qtune_bench sim_bench.cc synthesis_bench.cc opt_bench.cc study_bench.cc)
target_link_libraries(qtune_bench PRIVATE qtune::io qtune::sim qtune::problems qtune::solvers qtune::study benchmark::benchmark
                      qtune_build_flags)

# An experiment, not a benchmark (bench/README.md "The stiff SMC family"): ode23s against dopri5 on J of PID-SMC.
add_executable(qtune_stiff_experiment stiff_experiment.cc)
target_link_libraries(qtune_stiff_experiment PRIVATE qtune::io qtune::sim qtune::problems qtune_build_flags)

# An analysis, not a benchmark (bench/README.md "The evaluation engine, part 6"): the headroom of PSO's exact
# early stop on a recorded trace, and what a physical bound of the error still to come would add.
add_executable(qtune_prune_headroom prune_headroom.cc)
target_link_libraries(qtune_prune_headroom PRIVATE qtune::io qtune::sim qtune::problems qtune_build_flags)
if(QTUNE_BUILD_TESTS)
  # The analysis on a fresh PSO run: each pruned row's cost is the bound an independent re-run stops at, to the
  # bit, no completed row would have been stopped (exit 1 and the row on stderr otherwise), and the RHS calls
  # it counts with pruning are the run's own (summary.json).
  add_test(NAME PruneHeadroom.AgreesWithAFreshPsoTrace
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/prune_headroom_test.sh $<TARGET_FILE:qtune>
                   $<TARGET_FILE:qtune_prune_headroom> ${CMAKE_CURRENT_BINARY_DIR}/prune_headroom_test)
  set_tests_properties(PruneHeadroom.AgreesWithAFreshPsoTrace PROPERTIES
                       ENVIRONMENT "QTUNE_DATA_DIR=${PROJECT_SOURCE_DIR}/data" TIMEOUT 120)
endif()
