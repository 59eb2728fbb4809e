#include "qtune/json/reader.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "qtune/core/error.h"
#include "qtune/core/text.h"

namespace qtune::json {

std::string ReadInputFile(const std::filesystem::path& file, std::string_view label) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw InvalidInput(fmt::format("{}: is a directory, not a file", label));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InvalidInput(fmt::format("{}: cannot open file", label));
  std::string text;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    // A bound instead of a regular-file test, so that pipes work: /dev/zero ends here, not in bad_alloc.
    if (text.size() > kMaxInputBytes)
      throw InvalidInput(fmt::format("{}: larger than {} MiB (not a qtune input file?)", label, kMaxInputBytes >> 20));
  }
  if (in.bad()) throw InvalidInput(fmt::format("{}: reading failed", label));
  return text;
}

Json ParseStrict(const std::string& text, const std::string& where) {
  // nlohmann's lexer takes a NUL byte for the end of the input, so whatever follows one would be ignored. A NUL
  // inside a string is rejected by the parser itself; anywhere else it is rejected here, so no byte is skipped.
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw InvalidInput(fmt::format("{}: a NUL byte at offset {} (not a JSON text)", where, nul));
  std::vector<std::set<std::string>> keys;
  const Json::parser_callback_t check = [&](int depth, Json::parse_event_t event, Json& parsed) {
    if (depth > kMaxDepth) throw InvalidInput(fmt::format("{}: JSON nested deeper than {} levels", where, kMaxDepth));
    if (event == Json::parse_event_t::object_start) keys.emplace_back();
    else if (event == Json::parse_event_t::object_end) keys.pop_back();
    else if (event == Json::parse_event_t::key && !keys.back().insert(parsed.get<std::string>()).second)
      throw InvalidInput(fmt::format("{}: key '{}' appears twice in one object", where,
                                     Printable(parsed.get<std::string>())));
    return true;
  };
  try {
    return Json::parse(text, check);
  } catch (const Json::exception& e) {  // parse_error, or out_of_range for a number like 1e999
    // nlohmann's message carries the byte position; keep it on one line.
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    throw InvalidInput(fmt::format("{}: malformed JSON ({})", where, what));
  }
}

Json ReadFile(const std::filesystem::path& file) {
  return ParseStrict(ReadInputFile(file, file.string()), file.string());
}

std::string Echo(const Json& v) {
  // A value whose dump would be long (a large array) is cut anyway: dump the whole, then cut (inputs are bounded
  // by kMaxInputBytes and kMaxDepth, so the dump is too). Invalid UTF-8 in a string is replaced, not thrown on.
  return Printable(v.dump(-1, ' ', false, Json::error_handler_t::replace), 60);
}

Value::Value(const Json& j, std::string where) : j_(&j), where_(std::move(where)) {}

std::string Value::path() const {
  if (key_.empty()) return parent_;
  if (key_.front() == '[' || parent_.empty()) return parent_ + key_;
  return fmt::format("{}.{}", parent_, key_);
}

std::string Value::where() const {
  const std::string p = path();
  return p.empty() ? where_ : fmt::format("{}: {}", where_, p);
}

void Value::FailIn(std::string_view detail) const { throw InvalidInput(fmt::format("{}: {}", where(), detail)); }

void Value::Fail(std::string_view detail) const {
  // A top-level key reads as a name ("'mass' must be a number"); deeper, the path locates it
  // ("sweep.events.rate_rp: must be a number").
  if (!key_.empty() && key_.front() != '[' && parent_.empty())
    throw InvalidInput(fmt::format("{}: '{}' {}", where_, key_, detail));
  FailIn(detail);
}

double Value::AsNumber() const {
  if (!j_->is_number()) Fail(fmt::format("must be a number, got {}", Echo(*j_)));
  const double d = j_->get<double>();
  if (!std::isfinite(d)) Fail("must be finite");
  return d;
}

long long Value::AsInteger(long long lo, long long hi) const {
  const auto fail = [&] { Fail(fmt::format("must be an integer in [{}, {}], got {}", lo, hi, Echo(*j_))); };
  if (j_->is_number_unsigned()) {
    const auto u = j_->get<std::uint64_t>();
    if (hi < 0 || u > static_cast<std::uint64_t>(hi)) fail();
    const auto x = static_cast<long long>(u);
    if (x < lo) fail();
    return x;
  }
  if (j_->is_number_integer()) {
    const auto x = j_->get<long long>();
    if (x < lo || x > hi) fail();
    return x;
  }
  fail();
  return 0;  // not reached
}

std::string Value::AsString() const {
  if (!j_->is_string()) Fail(fmt::format("must be a string, got {}", Echo(*j_)));
  return j_->get<std::string>();
}

std::string Value::AsName(std::size_t max_bytes) const {
  const std::string s = AsString();
  if (s.empty()) Fail("must not be empty");
  if (s.size() > max_bytes) Fail(fmt::format("longer than {} characters", max_bytes));
  for (const unsigned char c : s) {
    if (c < 0x20 || c == 0x7f) Fail("must not contain control characters");
  }
  return s;
}

std::vector<double> Value::AsNumbers(long size) const {
  const std::string shape = size < 0 ? std::string("an array of numbers") : fmt::format("an array of {} numbers", size);
  const bool numbers = j_->is_array() && std::all_of(j_->begin(), j_->end(), [](const Json& x) { return x.is_number(); });
  if (!numbers || (size >= 0 && j_->size() != static_cast<std::size_t>(size)))
    Fail(fmt::format("must be {}, got {}", shape, Echo(*j_)));
  std::vector<double> out;
  out.reserve(j_->size());
  for (std::size_t i = 0; i < j_->size(); ++i) out.push_back(Element(i).AsNumber());
  return out;
}

Eigen::Vector3d Value::AsVector3() const {
  const std::vector<double> v = AsNumbers(3);
  return {v[0], v[1], v[2]};
}

Eigen::MatrixXd Value::AsMatrix(long max_size) const {
  if (!j_->is_array() || j_->empty()) Fail("must be a non-empty array of rows");
  const std::size_t cols = (*j_)[0].is_array() ? (*j_)[0].size() : 0;
  if (cols == 0) Fail("must be an array of non-empty rows (row-major nested arrays)");
  const auto max = static_cast<std::size_t>(max_size);
  if (j_->size() > max || cols > max)
    Fail(fmt::format("is {} x {}; at most {} x {} (dense solvers)", j_->size(), cols, max_size, max_size));
  Eigen::MatrixXd out(static_cast<Eigen::Index>(j_->size()), static_cast<Eigen::Index>(cols));
  for (std::size_t r = 0; r < j_->size(); ++r) {
    const Json& row = (*j_)[r];
    if (!row.is_array() || row.size() != cols) Fail(fmt::format("row {} does not have {} entries", r, cols));
    for (std::size_t c = 0; c < cols; ++c) {
      if (!row[c].is_number()) Fail(fmt::format("entry ({}, {}) is not a number", r, c));
      const double v = row[c].get<double>();
      if (!std::isfinite(v)) Fail(fmt::format("entry ({}, {}) is not finite", r, c));
      out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = v;
    }
  }
  return out;
}

std::size_t Value::ArraySize(std::size_t max_size) const {
  if (!j_->is_array()) Fail(fmt::format("must be a list, got {}", Echo(*j_)));
  if (j_->empty()) Fail("is empty");
  if (j_->size() > max_size) Fail(fmt::format("has {} entries, more than {}", j_->size(), max_size));
  return j_->size();
}

Value Value::Element(std::size_t i) const {
  if (!j_->is_array() || i >= j_->size()) Fail(fmt::format("has no element [{}]", i));
  return Value((*j_)[i], where_, path(), fmt::format("[{}]", i));
}

const Value& Value::RequireObject() const {
  if (!j_->is_object()) FailIn(fmt::format("expected a JSON object, got {}", Echo(*j_)));
  return *this;
}

void Value::OnlyKeys(std::initializer_list<std::string_view> allowed) const {
  RequireObject();
  for (const auto& [key, value] : j_->items()) {
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
      FailIn(fmt::format("unknown key '{}' (expected one of: {})", Printable(key), fmt::join(allowed, ", ")));
  }
}

bool Value::Has(std::string_view key) const {
  RequireObject();
  const auto it = j_->find(key);
  return it != j_->end() && !it->is_null();
}

bool Value::Contains(std::string_view key) const {
  RequireObject();
  return j_->contains(key);
}

Value Value::At(std::string_view key) const {
  RequireObject();
  const auto it = j_->find(key);
  if (it == j_->end()) FailIn(fmt::format("missing key '{}'", key));
  // The key is the file's text: printable in messages, so that they stay one line.
  return Value(*it, where_, path(), Printable(key));
}

std::optional<Value> Value::Find(std::string_view key) const {
  if (!Has(key)) return std::nullopt;
  return At(key);
}

double Value::NumberOr(std::string_view key, double fallback) const { return Has(key) ? Number(key) : fallback; }

std::optional<double> Value::OptionalNumber(std::string_view key) const {
  if (!Has(key)) return std::nullopt;
  return Number(key);
}

double Value::Positive(std::string_view key) const {
  const Value v = At(key);
  const double d = v.AsNumber();
  if (!(d > 0.0)) v.Fail(fmt::format("must be positive, got {}", d));
  return d;
}

double Value::NonNegative(std::string_view key) const {
  const Value v = At(key);
  const double d = v.AsNumber();
  if (!(d >= 0.0)) v.Fail(fmt::format("must be >= 0, got {}", d));
  return d;
}

double Value::NumberIn(std::string_view key, double lo, double hi) const {
  const Value v = At(key);
  const double d = v.AsNumber();
  if (!(d >= lo && d <= hi)) v.Fail(fmt::format("must be in [{}, {}], got {}", lo, hi, d));
  return d;
}

std::string Value::StringOr(std::string_view key, std::string_view fallback) const {
  return Has(key) ? String(key) : std::string(fallback);
}

void Value::DocumentationStrings() const {
  for (const char* key : {"source", "notes", "description"}) {
    if (Has(key)) (void)String(key);
  }
}

}  // namespace qtune::json
