// qtune: quadrotor controller tuning as black-box optimization. Data goes to stdout (tables or JSON),
// progress and errors to stderr. Exit codes: 0 success, 1 bad input or failure, 2 bad command line (an
// unknown option, a malformed value, a number out of its range: cli::OptionError).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <new>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>
#include <vector>

#include "commands.h"
#include "common.h"
#include "qtune/core/error.h"
#include "qtune/core/plugin.h"

namespace {

// Errors are one line: a name with a newline in it (--controller $'smc\nx') is shown escaped.
std::string OneLine(std::string s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) out += fmt::format("\\x{:02x}", static_cast<unsigned char>(c));
    else out += c;
  }
  return out;
}

// The help of the subcommand that was being parsed (qtune study run --help), not the top level's.
std::string HelpOf(const CLI::App& app) {
  std::string help = "qtune";
  for (const CLI::App* a = &app;;) {
    const auto subs = a->get_subcommands();
    if (subs.empty()) break;
    a = subs.front();
    help += " " + a->get_name();
  }
  return help;
}

// The plug-ins to load: QTUNE_PLUGINS's list, then every --plugin PATH / --plugin=PATH of the command line,
// in order. Read before the command line is parsed, so that what they register is in every --help text and
// check.
std::vector<std::string> PluginPaths(int argc, char** argv) {
  std::vector<std::string> paths;
  if (const char* env = std::getenv("QTUNE_PLUGINS")) paths = qtune::SplitPluginList(env);
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--") break;
    if (arg == "--plugin" && i + 1 < argc)
      paths.emplace_back(argv[++i]);
    else if (arg.starts_with("--plugin="))
      paths.emplace_back(arg.substr(9));
  }
  return paths;
}

}  // namespace

int main(int argc, char** argv) {
  for (const std::string& path : PluginPaths(argc, argv)) {
    try {
      qtune::LoadPlugin(path);
    } catch (const std::exception& e) {
      fmt::print(stderr, "qtune: error: --plugin {}\n", OneLine(e.what()));
      return 1;
    }
  }
  CLI::App app{"qtune: quadrotor controller tuning as black-box optimization (see README.md)", "qtune"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "qtune 0.1.0");
  // Loaded above; declared so the parser accepts it anywhere (fallthrough: after the subcommand too).
  std::vector<std::string> plugin_option;
  app.add_option(
         "--plugin", plugin_option,
         "A plug-in to load (a shared library built with qtune_add_plugin; repeatable; also QTUNE_PLUGINS, "
         "a ':'-separated list)")
      ->allow_extra_args(false);
  app.fallthrough();
  std::vector<std::pair<CLI::App*, qtune::cli::Run>> commands;
  auto add = [&](auto setup) {
    const std::size_t before = app.get_subcommands({}).size();
    qtune::cli::Run run = setup(app);
    commands.emplace_back(app.get_subcommands({}).at(before), std::move(run));
  };
  add(qtune::cli::SetupEvaluate);
  add(qtune::cli::SetupSweep);
  add(qtune::cli::SetupSynth);
  add(qtune::cli::SetupObjective);
  add(qtune::cli::SetupOptimize);
  add(qtune::cli::SetupCompare);
  add(qtune::cli::SetupReproduce);
  add(qtune::cli::SetupStudy);
  add(qtune::cli::SetupEnvelope);
  add(qtune::cli::SetupList);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = OneLine(e.what());
    // CLI11 reports a mistyped subcommand only as "A subcommand is required"; name it.
    const auto extra = app.remaining();
    if (app.get_subcommands().empty() && !extra.empty() && !extra.front().starts_with('-'))
      what = fmt::format("unknown subcommand '{}' (expected evaluate, sweep, synth, objective, optimize, compare, reproduce, study, envelope or list)", OneLine(extra.front()));
    fmt::print(stderr, "qtune: error: {} (run '{} --help')\n", what, HelpOf(app));
    return 2;
  }
  try {
    for (auto& [sub, run] : commands) {
      if (!sub->parsed()) continue;
      const int code = run();
      // Data that did not reach stdout (a closed pipe, a full disk) is a failure, not a silent success.
      if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
        fmt::print(stderr, "qtune: error: writing the results to standard output failed\n");
        return 1;
      }
      return code;
    }
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {  // a path that cannot be inspected (too long, ...)
    fmt::print(stderr, "qtune: error: {}\n", OneLine(e.what()));
    return 1;
  } catch (const std::system_error& e) {  // fmt's report of a failed write to stdout
    fmt::print(stderr, "qtune: error: writing the results failed ({})\n", OneLine(e.what()));
    return 1;
  } catch (
      const qtune::cli::OptionError& e) {  // a number out of range on the command line: as CLI11's errors
    fmt::print(stderr, "qtune: error: {} (run '{} --help')\n", OneLine(e.what()), HelpOf(app));
    return 2;
  } catch (const qtune::InvalidInput& e) {
    fmt::print(stderr, "qtune: error: {}\n", OneLine(e.what()));
    return 1;
  } catch (const nlohmann::json::exception& e) {
    // A JSON value of the wrong type that a reader did not check: still bad input, not a crash.
    fmt::print(stderr, "qtune: error: a JSON input has a value of the wrong type ({})\n", OneLine(e.what()));
    return 1;
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "qtune: error: out of memory (the inputs ask for more than this machine has)\n");
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "qtune: internal error: {}\n", OneLine(e.what()));
    return 1;
  }
}
