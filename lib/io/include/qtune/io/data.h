// Reading qtune's data files: plant parameters, scenarios and controller parameter sets (JSON), and finding the
// shipped data directory. Every malformed, incomplete or out-of-range file throws qtune::InvalidInput with a
// one-line message that names the file and the JSON path of the offending key (qtune/json/reader.h reads them).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "qtune/model/params.h"
#include "qtune/sim/controller.h"
#include "qtune/sim/scenario.h"

namespace qtune::io {

// The data directory (docs/architecture.md "Data directory"): $QTUNE_DATA_DIR if set (it must exist); else the
// first of DataDirCandidates() that holds plant/table2.json: the directory of the installed package the program
// was built against (SetPackageDataDir), <executable's directory>/../share/qtune/data (the installed CLI, wherever
// its prefix was moved), the source tree's data/ compiled into a build tree, the configured install location.
// Throws qtune::InvalidInput listing what it tried. Thread-safe.
std::filesystem::path DataDir();
std::vector<std::filesystem::path> DataDirCandidates();
// Called before main by the installed CMake package in every program that links qtune::io (its INTERFACE_SOURCES:
// lib/cmake/qtune/qtune_package_data_dir.cc), with <prefix>/share/qtune/data of the prefix the package was found
// in: so an embedding program finds the data of a relocated install with no configuration.
void SetPackageDataDir(const char* dir);

// "A shipped name or a file": one rule for every input that may be either (scenarios, parameter sets,
// objectives, plants, study specifications, and what comes next). An argument without a '/' that does not end
// in ".json" and is the stem of a file DataDir()/<folder>/<stem>.json is that shipped file; anything else is
// a path (relative to the working directory). An argument that is neither a shipped name nor an existing file
// throws qtune::InvalidInput ("unknown <what> 'x' (shipped: a, b, c; or a file path)"); a path that cannot be
// read is reported by its reader. So a shipped name always means the shipped file, and ./name reaches a file
// of that name.
struct DataFileArgument {
  std::filesystem::path path;  // the file to read
  bool shipped = false;        // a shipped name (path is under DataDir())
};
DataFileArgument ResolveDataFile(std::string_view arg, std::string_view folder, std::string_view what);
// The shipped names of DataDir()/<folder>: the stems of its .json files, sorted (empty if there is no
// folder).
std::vector<std::string> ShippedNames(std::string_view folder);

// data/plant/table2.json format: mass, gravity, inertia[3], rotor_inertia, arm_length, thrust_coefficient,
// drag_coefficient, translational_damping[3], rotational_damping[3], u1_max, u23_max, u4_max (SI units).
model::QuadrotorParams LoadPlantParams(const std::filesystem::path& file);
model::QuadrotorParams DefaultPlantParams();  // DataDir()/plant/table2.json

// data/scenarios/*.json (format: data/README.md). Validated.
sim::Scenario LoadScenario(const std::filesystem::path& file);
// A shipped scenario by name (s1, d1, d2, d3); throws naming the known ones for an unknown name.
sim::Scenario ShippedScenario(std::string_view name);
std::vector<std::string> ShippedScenarioNames();
// A shipped scenario name or a scenario file (ResolveDataFile's rule, folder "scenarios").
sim::Scenario ResolveScenario(std::string_view arg);

// A parameter file in the format of docs/model.md "Parameter files".
sim::ParameterSet LoadParameterSet(const std::filesystem::path& file);
// A published set name (e.g. "pid-pso", the file data/params/<arg>.json) or a parameter file
// (ResolveDataFile's rule, folder "params").
sim::ParameterSet ResolveParameterSet(std::string_view arg);
std::vector<std::string> PublishedSetNames();  // sorted

// Writes a parameter set as a parameter file (the format LoadParameterSet reads).
void SaveParameterSet(const sim::ParameterSet& set, const std::filesystem::path& file);

}  // namespace qtune::io
