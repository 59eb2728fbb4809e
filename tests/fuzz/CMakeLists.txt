# libFuzzer harnesses, one per input reader (docs/fuzzing.md): built with -DQTUNE_BUILD_FUZZERS=ON by clang, run
# by scripts/fuzz.sh, never by ctest.
function(qtune_fuzzer name)
  add_executable(qtune_fuzz_${name} ${name}_fuzz.cc)
  target_link_libraries(qtune_fuzz_${name} PRIVATE ${ARGN} qtune_build_flags)
  target_link_options(qtune_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(qtune_fuzzers qtune_fuzz_${name})
endfunction()

add_custom_target(qtune_fuzzers)
qtune_fuzzer(json qtune::io)
qtune_fuzzer(params qtune::io)
qtune_fuzzer(plant qtune::io)
qtune_fuzzer(scenario qtune::io)
qtune_fuzzer(objective qtune::problems)
qtune_fuzzer(study_spec qtune::study)
# The synth reader lives in the CLI's sources (cli/synth_input.cc), compiled in here.
qtune_fuzzer(synth_input qtune::control qtune::io nlohmann_json::nlohmann_json)
target_sources(qtune_fuzz_synth_input PRIVATE ${PROJECT_SOURCE_DIR}/cli/synth_input.cc)
target_include_directories(qtune_fuzz_synth_input PRIVATE ${PROJECT_SOURCE_DIR}/cli)
