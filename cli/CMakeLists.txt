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
# Plug-ins (qtune/core/plugin.h) link none of qtune's libraries: they use the executable's. So the executable
# exports its symbols (-rdynamic) and holds every object of qtune's static libraries, not only those main()
# reaches, so that whatever a plug-in calls is there.
set_target_properties(qtune PROPERTIES ENABLE_EXPORTS ON)
if(CMAKE_VERSION VERSION_LESS 3.24)
  message(WARNING "qtune: CMake ${CMAKE_VERSION} cannot link whole archives (3.24 can): plug-ins that call a qtune "
                  "function the executable does not use will fail to load")
else()
  set_property(TARGET qtune PROPERTY LINK_LIBRARY_OVERRIDE
    "WHOLE_ARCHIVE,qtune_core,qtune_ode,qtune_model,qtune_control,qtune_sim,qtune_opt,qtune_stats,qtune_json,qtune_io,qtune_study,qtune_problems,qtune_solvers")
endif()
