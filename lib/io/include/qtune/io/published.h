// The paper's published results (data/published/), shaped like qtune's JSON output so they can be compared
// key by key.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "qtune/sim/shipped_controllers.h"

namespace qtune::io {

// Published values for `scenario` (s1, d1, d2, d3) and a parameter set, under the keys of qtune's own output
// that they are comparable with (D2's recovery time as recovery_time_output_grid: the paper samples it on its
// 0.01 s grid), or nullopt when the set is not one of the published sets (recognized by its values, not its
// name) or the paper has no such row.
std::optional<nlohmann::json> PublishedResults(std::string_view scenario, const sim::ParameterSet& set);

// One table of data/published/ (e.g. "table9_d2.json"): an object whose "rows" is an array of objects with a
// string "controller" (and "set", except Table 6, whose sets are columns). A missing,
// malformed or misshapen file is qtune::InvalidInput naming it (the shipped data is incomplete, not "no paper
// value").
nlohmann::json ReadPublishedTable(const char* file);

// The row of a table ReadPublishedTable returned for `controller` and `set` ("pso", "baseline", ...; "" for
// Table 6, whose rows have no set), or null when the table has none.
nlohmann::json PublishedRow(const nlohmann::json& table, std::string_view controller, std::string_view set);

}  // namespace qtune::io
