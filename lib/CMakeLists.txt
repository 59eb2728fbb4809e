# Each module of lib/ is its own target with its own include root (lib/<module>/include), so an include that
# crosses the dependency graph the wrong way fails to compile. Public headers are <qtune/<module>/...>.
function(qtune_module name)
  cmake_parse_arguments(M "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${name}/src/*.cc")
  if(sources)
    add_library(qtune_${name} ${sources})
    target_include_directories(qtune_${name} PUBLIC
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/${name}/include>
      $<INSTALL_INTERFACE:include>)
    target_link_libraries(qtune_${name} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS} $<BUILD_INTERFACE:qtune_build_flags>)
  else()  # header-only module
    add_library(qtune_${name} INTERFACE)
    target_include_directories(qtune_${name} INTERFACE
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/${name}/include>
      $<INSTALL_INTERFACE:include>)
    target_link_libraries(qtune_${name} INTERFACE ${M_DEPS})
  endif()
  add_library(qtune::${name} ALIAS qtune_${name})
  set_target_properties(qtune_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
endfunction()

qtune_module(core  DEPS Eigen3::Eigen fmt::fmt PRIVATE_DEPS ${CMAKE_DL_LIBS})  # dl: plug-ins (qtune/core/plugin.h)
qtune_module(ode   DEPS qtune::core)
qtune_module(model DEPS qtune::core)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LAPACKE REQUIRED IMPORTED_TARGET lapacke)
qtune_module(control DEPS qtune::model PRIVATE_DEPS PkgConfig::LAPACKE)
qtune_module(sim   DEPS qtune::ode qtune::control qtune::model)
# The shipped controller plug-ins, one file each (lib/sim/src/controllers/registry.cc lists them).
file(GLOB controller_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/sim/src/controllers/*.cc")
target_sources(qtune_sim PRIVATE ${controller_sources})
find_package(Threads REQUIRED)
qtune_module(opt   DEPS qtune::core Threads::Threads)
# Rank tests and descriptive statistics of studies; Boost.Math's distributions (header-only).
find_package(Boost 1.74 REQUIRED)
qtune_module(stats DEPS qtune::core PRIVATE_DEPS Boost::headers)
# The one strict JSON parser and value reader of every input (qtune/json/reader.h): below the simulator, so that
# lib/study reads its specifications without linking it.
qtune_module(json  DEPS qtune::core nlohmann_json::nlohmann_json)
qtune_module(io    DEPS qtune::sim qtune::json)
if(TARGET qtune_io)
  get_target_property(_t qtune_io TYPE)
endif()
if(NOT _t STREQUAL "INTERFACE_LIBRARY")
  target_compile_definitions(qtune_io PRIVATE QTUNE_DATA_DIR_DEFAULT="${QTUNE_DATA_DIR_DEFAULT}"
                             QTUNE_DATA_DIR_INSTALLED="${CMAKE_INSTALL_FULL_DATADIR}/qtune/data")
endif()

# Multi-seed studies: specification, runner, SQLite store, MPI engine, statistics and exports. It sees lib/opt,
# lib/stats and lib/json only; the names of problems and optimizers come from a Catalog its caller passes in.
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
set(MPI_CXX_SKIP_MPICXX ON)  # the C API from C++; the deprecated C++ bindings are not wanted
find_package(MPI COMPONENTS CXX)
qtune_module(study DEPS qtune::opt qtune::stats PRIVATE_DEPS qtune::json SQLite::SQLite3 OpenSSL::Crypto)
target_compile_definitions(qtune_study PRIVATE QTUNE_VERSION="${PROJECT_VERSION}")
if(MPI_CXX_FOUND)
  target_sources(qtune_study PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/study/src/mpi/mpi_runner.cc)
  target_link_libraries(qtune_study PRIVATE MPI::MPI_CXX)
  set(QTUNE_HAVE_MPI ON PARENT_SCOPE)
  message(STATUS "qtune: MPI found (${MPI_CXX_LIBRARIES}): qtune study run works under mpirun")
else()
  target_sources(qtune_study PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/study/src/mpi/no_mpi.cc)
  set(QTUNE_HAVE_MPI OFF PARENT_SCOPE)
  message(STATUS "qtune: MPI not found: qtune study run is built without the MPI engine")
endif()
