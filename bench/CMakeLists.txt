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
