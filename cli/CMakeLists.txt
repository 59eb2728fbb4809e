# The qtune executable: one file per subcommand (an options struct, a setup and a run function).
add_executable(qtune
  main.cc
  report.cc
  evaluate_command.cc
  sweep_command.cc
  synth_command.cc
  synth_input.cc
  objective_command.cc
  optimize_command.cc
  compare_command.cc
  reproduce_command.cc
  study_command.cc
  envelope_command.cc
  list_command.cc)
target_include_directories(qtune PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(qtune PRIVATE qtune::solvers qtune::problems qtune::study qtune::io qtune::sim CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
                      qtune_build_flags)
