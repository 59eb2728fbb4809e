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

// data/plant/table2.json format: mass, gravity, inertia[3], rotor_inertia, arm_length, thrust_coefficient,
// drag_coefficient, translational_damping[3], rotational_damping[3], u1_max, u23_max, u4_max (SI units).
model::QuadrotorParams LoadPlantParams(const std::filesystem::path& file);
model::QuadrotorParams DefaultPlantParams();  // DataDir()/plant/table2.json

// data/scenarios/*.json (format: data/README.md). Validated.
sim::Scenario LoadScenario(const std::filesystem::path& file);
// A shipped scenario by name (s1, d1, d2, d3); throws naming the known ones for an unknown name.
sim::Scenario ShippedScenario(std::string_view name);
std::vector<std::string> ShippedScenarioNames();
// A shipped scenario name, or a path to a scenario file (anything with a '/' or ending in .json).
sim::Scenario ResolveScenario(std::string_view arg);

// A parameter file in the format of docs/model.md "Parameter files".
sim::ParameterSet LoadParameterSet(const std::filesystem::path& file);
// `arg` is a published set name (e.g. "pid-pso", a file data/params/<arg>.json) or a path to a parameter file.
sim::ParameterSet ResolveParameterSet(std::string_view arg);
std::vector<std::string> PublishedSetNames();  // sorted

// Writes a parameter set as a parameter file (the format LoadParameterSet reads).
void SaveParameterSet(const sim::ParameterSet& set, const std::filesystem::path& file);

}  // namespace qtune::io
