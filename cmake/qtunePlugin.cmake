# qtune_add_plugin(<target> <source>...): a qtune plug-in, a shared library the qtune CLI loads with
# --plugin PATH or QTUNE_PLUGINS (qtune/core/plugin.h says what it must define, docs/controllers.md shows one).
# It compiles against qtune's headers (and Eigen's, fmt's and nlohmann-json's, which they include) and links none
# of qtune's libraries: at load time it uses the copies in the qtune executable, which exports them, so what it
# registers lands in the registries the CLI reads. The file is <target>.so in the target's output directory.
function(qtune_add_plugin target)
  if(NOT ARGN)
    message(FATAL_ERROR "qtune_add_plugin(${target}): no source files")
  endif()
  add_library(${target} MODULE ${ARGN})
  foreach(_qtune_component core ode model control sim opt stats json io study problems solvers)
    foreach(_qtune_target qtune::${_qtune_component} qtune_${_qtune_component})
      if(TARGET ${_qtune_target})
        target_include_directories(${target} PRIVATE
          $<TARGET_PROPERTY:${_qtune_target},INTERFACE_INCLUDE_DIRECTORIES>)
        break()
      endif()
    endforeach()
  endforeach()
  # Header-only for the plug-in, except fmt, which it links as the shared library the executable links too.
  foreach(_qtune_dependency Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json)
    if(TARGET ${_qtune_dependency})
      target_link_libraries(${target} PRIVATE ${_qtune_dependency})
    endif()
  endforeach()
  target_compile_features(${target} PRIVATE cxx_std_20)
  set_target_properties(${target} PROPERTIES PREFIX "" POSITION_INDEPENDENT_CODE ON)
endfunction()
