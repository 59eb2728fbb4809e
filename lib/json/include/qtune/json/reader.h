// Reading qtune's JSON inputs: the one strict parser and the one reader of values in them. Every reader of user
// input (plant, scenario, parameter, objective and study files, synth inputs, the published tables) goes
// through this header, so that a key is checked, a number is required finite and a name is kept printable in one
// way, and every message has one of two shapes:
//
//   <where>: '<key>' <what is wrong>         a top-level value:   plant.json: 'mass' must be a number, got "x"
//   <where>: <JSON path>: <what is wrong>    any other value, and objects:
//                                            d3.json: sweep.events.rate_rp: must be a number, got "x"
//                                            d3.json: sweep.events: missing key 'rate_rp'
//
// <where> names the input as the user gave it (a file's path, or an option such as "--input m.json"); the JSON
// path is dotted keys and [index] subscripts from the document's root, left out at the root itself. Every failure
// is qtune::InvalidInput with one line: text echoed from the input (keys, names, values) passes through
// qtune::Printable, so a newline or an escape sequence in a file cannot split the message or reach the terminal.
//
// Depends on lib/core and nlohmann-json only: the study module and other readers above lib/core use it without
// linking the simulator. Thread-safe: everything here is a pure function of its arguments, and a Value is a view
// of a document the caller keeps alive (it holds a pointer to it; ownership stays with the caller).
#pragma once

#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace qtune::json {

using Json = nlohmann::json;

// No input of qtune's nests past a few levels: a deeper document is garbage, and echoing it in a message would
// recurse that deep.
inline constexpr int kMaxDepth = 64;
// An input file larger than this is a mistake (a device such as /dev/zero, a log given for a spec).
inline constexpr std::size_t kMaxInputBytes = 64u << 20;

// The whole text of an input file. `label` prefixes the messages (the file as the user named it, or the option).
// A directory, an unopenable file or more than kMaxInputBytes is InvalidInput; pipes (/dev/stdin, <(...)) are
// read like files.
std::string ReadInputFile(const std::filesystem::path& file, std::string_view label);

// nlohmann's parser with the checks it does not make: a key repeated in one object is an error (JSON leaves it
// undefined, nlohmann keeps the last value, which would hide a duplicated key), a NUL byte anywhere is an error
// (nlohmann's lexer would stop there and ignore the rest), and nesting deeper than kMaxDepth is an error. A
// number too large for a double (1e999) is malformed. Messages start with `where`.
Json ParseStrict(const std::string& text, const std::string& where);
// ReadInputFile then ParseStrict, both named by the file's path.
Json ReadFile(const std::filesystem::path& file);

// A JSON value echoed in a message: compact, printable, cut after about 60 bytes.
std::string Echo(const Json& v);

// A value inside a parsed document, with where it came from. The checked accessors return C++ values or throw
// InvalidInput naming the input and the JSON path; none of them accepts NaN or infinity (JSON cannot spell them and
// ParseStrict rejects a number too large for a double, so the check is a guard for documents built elsewhere).
class Value {
 public:
  // The root of a document read from `where` (a path, or a label such as "--input m.json").
  Value(const Json& j, std::string where);

  const Json& raw() const { return *j_; }
  // "<where>: <path>", or "<where>" at the root: the prefix of the messages about this value as an object.
  std::string where() const;
  // The JSON path of this value from the root ("" at the root), e.g. "sweep.events" or "problems[2]".
  std::string path() const;
  // Throws InvalidInput naming this value: "<where>: '<key>' <detail>" for a member of the root object, else
  // "<where()>: <detail>".
  [[noreturn]] void Fail(std::string_view detail) const;

  bool IsObject() const { return j_->is_object(); }
  bool IsArray() const { return j_->is_array(); }
  bool IsString() const { return j_->is_string(); }
  bool IsNull() const { return j_->is_null(); }

  // ---- This value as a C++ value.
  // A finite JSON number.
  double AsNumber() const;
  // A JSON integer in [lo, hi] (600.0 or 6e2 is not a count: a count is written as an integer).
  long long AsInteger(long long lo, long long hi) const;
  // A JSON string, as it is.
  std::string AsString() const;
  // A name: a non-empty string of at most `max_bytes` bytes with no control characters (names are printed in
  // tables, file names and messages).
  std::string AsName(std::size_t max_bytes = 200) const;
  // An array of exactly `size` finite numbers (any size for size < 0).
  std::vector<double> AsNumbers(long size = -1) const;
  Eigen::Vector3d AsVector3() const;
  // A matrix as row-major nested arrays: at least one row, every row the same non-zero length, finite entries,
  // at most max_size x max_size (qtune's dense solvers are O(n^3): beyond that an input is a mistake).
  Eigen::MatrixXd AsMatrix(long max_size = 1000) const;
  // A non-empty array of at most max_size elements.
  std::size_t ArraySize(std::size_t max_size = 10'000) const;
  Value Element(std::size_t i) const;  // of an array (checked)

  // ---- This value as an object (the constructor of an object's reader does not require it: call RequireObject
  // or any member below, each of which does).
  const Value& RequireObject() const;
  // Rejects any key outside `allowed`: a typo would otherwise be a silent default.
  void OnlyKeys(std::initializer_list<std::string_view> allowed) const;
  // The key is present and not null (null is how a data file leaves an optional value out).
  bool Has(std::string_view key) const;
  // The key is present, null or not (for inputs where null is no value at all: "budget": null is an error).
  bool Contains(std::string_view key) const;
  // The member `key`; missing is InvalidInput ("missing key 'key'").
  Value At(std::string_view key) const;
  std::optional<Value> Find(std::string_view key) const;  // nullopt when absent or null

  double Number(std::string_view key) const { return At(key).AsNumber(); }
  double NumberOr(std::string_view key, double fallback) const;
  std::optional<double> OptionalNumber(std::string_view key) const;
  // Range-checked numbers: the message states the range and the value.
  double Positive(std::string_view key) const;     // > 0
  double NonNegative(std::string_view key) const;  // >= 0
  double NumberIn(std::string_view key, double lo, double hi) const;  // in [lo, hi]
  long long Integer(std::string_view key, long long lo, long long hi) const { return At(key).AsInteger(lo, hi); }
  std::string String(std::string_view key) const { return At(key).AsString(); }
  std::string StringOr(std::string_view key, std::string_view fallback) const;
  std::string Name(std::string_view key, std::size_t max_bytes = 200) const { return At(key).AsName(max_bytes); }
  Eigen::Vector3d Vector3(std::string_view key) const { return At(key).AsVector3(); }
  // The documentation keys "source", "notes" and "description", when present, must be strings (a number there
  // is a mistake, not a note).
  void DocumentationStrings() const;

 private:
  Value(const Json& j, std::string where, std::string parent, std::string key)
      : j_(&j), where_(std::move(where)), parent_(std::move(parent)), key_(std::move(key)) {}
  [[noreturn]] void FailIn(std::string_view detail) const;  // "<where()>: <detail>"
  const Json* j_;
  std::string where_;
  std::string parent_;  // the JSON path of the object or array holding this value ("" at and below the root)
  std::string key_;     // this value's key in it (printable), "[i]" for an element, "" for the root
};

}  // namespace qtune::json
