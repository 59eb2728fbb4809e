#include "qtune/core/plugin.h"

#include <dlfcn.h>
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <mutex>
#include <system_error>

#include "qtune/core/error.h"

namespace qtune {
namespace {

std::mutex& Mutex() {
  static std::mutex m;
  return m;
}
std::vector<std::string>& Loaded() {
  static std::vector<std::string> loaded;
  return loaded;
}

}  // namespace

void LoadPlugin(const std::string& path) {
  const std::lock_guard lock(Mutex());
  if (path.empty()) throw InvalidInput("plug-in: the path is empty");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InvalidInput(fmt::format("{}: no such plug-in file", path));
  const std::string canonical = std::filesystem::weakly_canonical(path, ec).string();
  if (std::find(Loaded().begin(), Loaded().end(), canonical) != Loaded().end())
    throw InvalidInput(fmt::format("{}: this plug-in is already loaded", path));
  // dlopen treats a name without '/' as a library to search for; a plug-in is always a file.
  const std::string open_path = path.find('/') == std::string::npos ? "./" + path : path;
  void* handle = ::dlopen(open_path.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (handle == nullptr) {
    const char* why = ::dlerror();
    throw InvalidInput(fmt::format("{}: cannot load the plug-in ({})", path, why ? why : "unknown reason"));
  }
  // Never dlclose'd: the registries keep pointers into the plug-in's code for the rest of the program.
  using VersionFn = int (*)();
  using RegisterFn = const char* (*)();
  const auto version = reinterpret_cast<VersionFn>(::dlsym(handle, "qtune_plugin_interface_version"));
  const auto registration = reinterpret_cast<RegisterFn>(::dlsym(handle, "qtune_plugin_register"));
  if (version == nullptr || registration == nullptr)
    throw InvalidInput(
        fmt::format("{}: not a qtune plug-in (no QTUNE_PLUGIN entry points; qtune/core/plugin.h)", path));
  if (const int v = version(); v != kPluginInterfaceVersion)
    throw InvalidInput(
        fmt::format("{}: built for plug-in interface {}, this qtune has {} (rebuild it against this "
                    "qtune)",
                    path, v, kPluginInterfaceVersion));
  Loaded().push_back(canonical);  // before registering: a half-registered plug-in must not be loaded again
  if (const char* error = registration())
    throw InvalidInput(fmt::format("{}: the plug-in's registration failed: {}", path, error));
}

std::vector<std::string> SplitPluginList(std::string_view list) {
  std::vector<std::string> out;
  while (!list.empty()) {
    const std::size_t colon = list.find(':');
    const std::string_view entry = list.substr(0, colon);
    if (!entry.empty()) out.emplace_back(entry);
    if (colon == std::string_view::npos) break;
    list.remove_prefix(colon + 1);
  }
  return out;
}

std::vector<std::string> LoadedPlugins() {
  const std::lock_guard lock(Mutex());
  return Loaded();
}

}  // namespace qtune
