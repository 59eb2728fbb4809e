# Tuning problems (one family per controller configuration, the objective J), test functions, registry.
file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(qtune_problems ${sources})
add_library(qtune::problems ALIAS qtune_problems)
target_include_directories(qtune_problems PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                 $<INSTALL_INTERFACE:include>)
target_link_libraries(qtune_problems PUBLIC qtune::opt qtune::sim qtune::io qtune::study PRIVATE nlohmann_json::nlohmann_json
                      $<BUILD_INTERFACE:qtune_build_flags>)
set_target_properties(qtune_problems PROPERTIES EXPORT_NAME problems POSITION_INDEPENDENT_CODE ON)
