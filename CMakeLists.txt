cmake_minimum_required(VERSION 3.20)
project(qtune VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Quadrotor controller tuning as black-box optimization")
include(GNUInstallDirs)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(QTUNE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(QTUNE_BUILD_BENCHMARKS "Build the Google Benchmark suites" ON)
option(QTUNE_BUILD_FUZZERS "Build the libFuzzer harnesses of the input readers (clang; tests/fuzz)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

# One set of warnings and floating-point flags for every target: -ffp-contract=off keeps step counts
# identical between builds (fused multiply-add changes rounding, hence the step-size sequence).
# Internal: applied to qtune's own targets only (BUILD_INTERFACE), never exported to the installed package.
add_library(qtune_build_flags INTERFACE)
target_compile_options(qtune_build_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -ffp-contract=off)

# -DQTUNE_SANITIZE=address,undefined: AddressSanitizer and/or UndefinedBehaviorSanitizer on everything built here
# (libraries, CLI, tests; docs/fuzzing.md). Global rather than on qtune_build_flags: the test executables and the
# CLI must be instrumented too, and nothing of it reaches the installed package's targets. Undefined behaviour
# aborts (-fno-sanitize-recover) so that a ctest run fails on it instead of printing and passing.
set(QTUNE_SANITIZE "" CACHE STRING "Sanitizers for a checking build: address, undefined, or address,undefined")
if(QTUNE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "QTUNE_BUILD_FUZZERS needs clang's libFuzzer (configure with CXX=clang++), "
                        "not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # A harness without the sanitizers would miss most of what fuzzing finds.
  if(NOT QTUNE_SANITIZE)
    set(QTUNE_SANITIZE address,undefined)
  endif()
  # Coverage instrumentation everywhere; only the harnesses link libFuzzer's main (tests/fuzz).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(QTUNE_SANITIZE)
  string(REPLACE "," ";" _sanitizers "${QTUNE_SANITIZE}")
  foreach(_s IN LISTS _sanitizers)
    if(NOT _s MATCHES "^(address|undefined)$")
      message(FATAL_ERROR "QTUNE_SANITIZE='${QTUNE_SANITIZE}': unknown sanitizer '${_s}' "
                          "(expected a comma list of address and undefined)")
    endif()
  endforeach()
  list(REMOVE_DUPLICATES _sanitizers)
  list(JOIN _sanitizers "," _sanitize_flag)
  set(QTUNE_SANITIZE_FLAGS -fsanitize=${_sanitize_flag} -fno-omit-frame-pointer)
  if("undefined" IN_LIST _sanitizers)
    list(APPEND QTUNE_SANITIZE_FLAGS -fno-sanitize-recover=undefined)
  endif()
  if("address" IN_LIST _sanitizers)
    # Eigen assumes glibc's malloc is 16-byte aligned only without __SANITIZE_ADDRESS__; our instrumented code
    # would then free Eigen blocks with its "handmade" aligned free while Debian's uninstrumented Ceres and Ipopt,
    # which export their own instances of Eigen's templates, use plain malloc/free: a block crossing between them
    # is freed the wrong way (docs/fuzzing.md). ASan's malloc is 16-byte aligned on x86-64, so the assumption holds.
    list(APPEND QTUNE_SANITIZE_FLAGS -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
  endif()
  add_compile_options(${QTUNE_SANITIZE_FLAGS})
  add_link_options(${QTUNE_SANITIZE_FLAGS})
  message(STATUS "qtune: sanitizers ${_sanitize_flag}")
endif()

# Where the shipped data (plant parameters, scenarios, parameter sets, published results) is found at run time:
# the QTUNE_DATA_DIR environment variable, else this compiled-in default.
set(QTUNE_DATA_DIR_DEFAULT "${CMAKE_CURRENT_SOURCE_DIR}/data" CACHE PATH "Default data directory")

include(cmake/qtunePlugin.cmake)  # qtune_add_plugin, for the tests' plug-in and the installed package
add_subdirectory(lib)
add_subdirectory(problems)
add_subdirectory(solvers)
add_subdirectory(cli)

# cmake --install: headers, static libraries with the qtune:: targets, qtuneConfig.cmake, the data, the CLI.
include(CMakePackageConfigHelpers)
set(QTUNE_EXPORTED_TARGETS qtune_core qtune_ode qtune_model qtune_control qtune_sim qtune_opt
    qtune_json qtune_io qtune_stats qtune_study qtune_problems qtune_solvers)
install(TARGETS ${QTUNE_EXPORTED_TARGETS} EXPORT qtuneTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(module core ode model control sim opt json io stats study)
  install(DIRECTORY lib/${module}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
install(DIRECTORY problems/include/ solvers/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/qtune/data)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})  # the documents the headers cite
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(TARGETS qtune RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT qtuneTargets NAMESPACE qtune:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qtune)
set(QTUNE_INSTALL_PKGDATADIR ${CMAKE_INSTALL_DATADIR}/qtune/data)
configure_package_config_file(cmake/qtuneConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/qtuneConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qtune
                              PATH_VARS QTUNE_INSTALL_PKGDATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/qtuneConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/qtuneConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/qtuneConfigVersion.cmake
              cmake/qtune_package_data_dir.cc.in cmake/qtunePlugin.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qtune)

if(QTUNE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(QTUNE_BUILD_FUZZERS OR QTUNE_BUILD_TESTS)
  add_subdirectory(tests/fuzz)  # the libFuzzer programs, and in test builds their seed replays
endif()
if(QTUNE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
