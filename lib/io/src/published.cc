#include "qtune/io/published.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "qtune/core/error.h"
#include "qtune/io/data.h"
#include "qtune/json/reader.h"

namespace qtune::io {
namespace {

using nlohmann::json;

// Every published value is a number, or null for the paper's dash; the only strings are names. A value of
// another type would silently drop out of the comparison.
void RequireNumericLeaves(const qtune::json::Value& v, std::string_view key) {
  static constexpr std::string_view kNames[] = {"controller", "set", "class", "selected",
                                                "improvement_relative_to"};
  if (v.IsObject()) {
    for (const auto& [k, x] : v.raw().items()) RequireNumericLeaves(v.At(k), k);
  } else if (v.IsArray()) {
    for (std::size_t i = 0; i < v.raw().size(); ++i) RequireNumericLeaves(v.Element(i), key);
  } else if (!(v.raw().is_number() || v.IsNull())) {
    const bool name = std::find(std::begin(kNames), std::end(kNames), key) != std::end(kNames);
    if (!(name && v.IsString()))
      v.Fail(fmt::format("must be a number or null, got {}", qtune::json::Echo(v.raw())));
  }
}

json WithoutKeys(json row, std::initializer_list<const char*> keys) {
  for (const char* k : keys) row.erase(k);
  return row;
}

}  // namespace

json PublishedRow(const json& table, std::string_view controller, std::string_view set) {
  if (!table.is_object() || !table.contains("rows")) return json();
  for (const auto& row : table["rows"]) {
    if (row.value("controller", "") == controller && row.value("set", "") == set) return row;
  }
  return json();
}

json ReadPublishedTable(const char* file) {
  const std::filesystem::path p = io::DataDir() / "published" / file;
  json table = qtune::json::ReadFile(p);
  const qtune::json::Value t(table, p.string());
  t.RequireObject();
  const qtune::json::Value rows = t.At("rows");
  if (!rows.IsArray()) rows.Fail("must be an array of rows");
  // Table 6 has one row per controller (its sets are columns); the others one per controller and set.
  const bool per_set = std::string_view(file) != "table6_objective.json";
  for (std::size_t i = 0; i < rows.raw().size(); ++i) {
    const qtune::json::Value row = rows.Element(i);
    row.RequireObject();
    (void)row.String("controller");
    if (per_set) (void)row.String("set");
    RequireNumericLeaves(row, "");
  }
  return table;
}

std::optional<json> PublishedResults(std::string_view scenario, const sim::ParameterSet& set) {
  // Which published set has exactly these values?
  std::string published;
  for (const auto& name : io::PublishedSetNames()) {
    try {
      const auto candidate = io::ResolveParameterSet(name);
      if (candidate.controller == set.controller && candidate.values == set.values) {
        published = name;
        break;
      }
    } catch (const std::exception&) {
      continue;
    }
  }
  if (published.empty()) return std::nullopt;
  const std::string controller(set.controller_name());
  const std::string which = published.substr(published.find('-') + 1);

  json out;
  if (scenario == "s1") {
    const json row = PublishedRow(ReadPublishedTable("table7_s1.json"), controller, which);
    if (row.is_null()) return std::nullopt;
    out = WithoutKeys(row, {"controller", "set"});
  } else if (scenario == "d1") {
    const json row = PublishedRow(ReadPublishedTable("table8_d1.json"), controller, which);
    const json pos = PublishedRow(ReadPublishedTable("tableA5_d1_position.json"), controller, which);
    const json att = PublishedRow(ReadPublishedTable("tableA6_d1_attitude.json"), controller, which);
    if (row.is_null() && pos.is_null() && att.is_null()) return std::nullopt;
    if (!row.is_null()) out = WithoutKeys(row, {"controller", "set"});
    json channels = json::object();
    if (!pos.is_null()) channels.update(pos["channels"]);
    if (!att.is_null()) channels.update(att["channels"]);
    out["channels"] = channels;
  } else if (scenario == "d2") {
    const json row = PublishedRow(ReadPublishedTable("table9_d2.json"), controller, which);
    if (row.is_null()) return std::nullopt;
    out = WithoutKeys(row, {"controller", "set"});
    // Table 9's recovery time is read on the paper's 0.01 s output grid (docs/model.md section 4): it is
    // compared with qtune's recovery on the same grid, not with the continuous-time one.
    if (out.contains("recovery_time")) {
      out["recovery_time_output_grid"] = out["recovery_time"];
      out.erase("recovery_time");
    }
  } else if (scenario == "d3") {
    const json row = PublishedRow(ReadPublishedTable("table10_d3.json"), controller, which);
    if (row.is_null()) return std::nullopt;
    out["summary"] = WithoutKeys(row, {"controller", "set", "failed_sectors"});
  } else {
    return std::nullopt;
  }
  return out;
}

}  // namespace qtune::io
