// Plug-ins: shared libraries that add controllers, reported metrics or optimizers to a program that loads
// them. The qtune CLI loads them with --plugin PATH (any number, before or after the subcommand) and from the
// QTUNE_PLUGINS environment variable (a ':'-separated list of paths), before it parses anything else, so the
// additions are in --help, `qtune list`, parameter files, objectives and study specs like the shipped ones.
// docs/controllers.md ("A plug-in for the CLI") walks through one.
//
// Writing one: in exactly one source file,
//
//   #include "qtune/core/plugin.h"
//   void RegisterMine() {  // runs once, when the plug-in is loaded
//     qtune::sim::RegisterController(std::make_unique<qtune::sim::CascadeController<MyTraits>>());
//     qtune::solvers::RegisterOptimizer({...});   // and/or sim::RegisterReportedMetric(...)
//   }
//   QTUNE_PLUGIN(RegisterMine)
//
// and build it with the installed package's CMake function, which compiles against the installed headers and
// links none of qtune's libraries (the plug-in uses the loading program's copy, so its registrations land in
// the registries the program reads):
//
//   find_package(qtune REQUIRED)
//   qtune_add_plugin(my_plugin my_plugin.cc)   # -> my_plugin.so
//
// Compatibility: a plug-in must be built against the same qtune version as the program that loads it (the
// C++ types it shares with the program have no stable ABI); the loader refuses one built for another plug-in
// interface version (kPluginInterfaceVersion) with a message naming both.
//
// Thread safety: load plug-ins at start-up, before any evaluation runs (registration takes the registries'
// locks but must not race with lookups of the same names). A loaded plug-in stays loaded until the program
// exits.
#pragma once

#include <exception>
#include <string>
#include <string_view>
#include <vector>

namespace qtune {

// The plug-in interface: raised when the entry points' meaning changes.
inline constexpr int kPluginInterfaceVersion = 1;

// Opens the shared library at `path` (dlopen, every symbol resolved now) and runs its registration function.
// Throws qtune::InvalidInput whose message starts with `path`: a file that does not exist or cannot be loaded
// (with the loader's reason, e.g. an undefined symbol), a library without QTUNE_PLUGIN's entry points, one of
// another interface version, and a registration that threw (its message: a name already taken, a bad
// descriptor). Loading the same path twice is refused (the second registration would collide).
void LoadPlugin(const std::string& path);

// The paths of a ':'-separated list (QTUNE_PLUGINS), empty entries skipped.
std::vector<std::string> SplitPluginList(std::string_view list);

// The plug-ins loaded so far, in order, by their canonical paths.
std::vector<std::string> LoadedPlugins();

namespace plugin_detail {
// The entry point's exception barrier: runs `registration` and returns its failure as a message (empty:
// none), so no exception crosses the C-linkage entry point.
template <class F>
std::string RunRegistration(F&& registration) noexcept {
  try {
    registration();
    return std::string();
  } catch (const std::exception& e) {
    return e.what()[0] ? e.what() : "the registration threw an exception with an empty message";
  } catch (...) {
    return "the registration threw an exception that is not a std::exception";
  }
}
}  // namespace plugin_detail

}  // namespace qtune

// The entry points of a plug-in: its interface version, and its registration, which returns null on success
// or a message (owned by the plug-in, valid until the next call) on failure. `registration` is a function
// taking no arguments.
#define QTUNE_PLUGIN(registration)                                                         \
  extern "C" __attribute__((visibility("default"))) int qtune_plugin_interface_version() { \
    return ::qtune::kPluginInterfaceVersion;                                               \
  }                                                                                        \
  extern "C" __attribute__((visibility("default"))) const char* qtune_plugin_register() {  \
    static std::string qtune_plugin_error;                                                 \
    qtune_plugin_error = ::qtune::plugin_detail::RunRegistration(registration);            \
    return qtune_plugin_error.empty() ? nullptr : qtune_plugin_error.c_str();              \
  }
