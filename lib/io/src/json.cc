#include "qtune/io/json.h"

#include <algorithm>
#include <set>
#include <vector>

#include <fmt/format.h>

#include "qtune/core/error.h"
#include "qtune/core/text.h"
#include "qtune/io/data.h"

namespace qtune::io {

using nlohmann::json;

json ParseJsonStrict(const std::string& text, const std::string& where) {
  // nlohmann's lexer takes a NUL byte for the end of the input, so whatever follows one would be ignored. A NUL
  // inside a string is rejected by the parser itself; anywhere else it is rejected here, so no byte is skipped.
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw InvalidInput(fmt::format("{}: a NUL byte at offset {} (not a JSON text)", where, nul));
  std::vector<std::set<std::string>> keys;
  const json::parser_callback_t check = [&](int depth, json::parse_event_t event, json& parsed) {
    if (depth > kMaxJsonDepth)
      throw InvalidInput(fmt::format("{}: JSON nested deeper than {} levels", where, kMaxJsonDepth));
    if (event == json::parse_event_t::object_start) keys.emplace_back();
    else if (event == json::parse_event_t::object_end) keys.pop_back();
    else if (event == json::parse_event_t::key && !keys.back().insert(parsed.get<std::string>()).second)
      throw InvalidInput(fmt::format("{}: key '{}' appears twice in one object", where,
                                     Printable(parsed.get<std::string>())));
    return true;
  };
  try {
    return json::parse(text, check);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number like 1e999
    // nlohmann's message carries the byte position; keep it on one line.
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    throw InvalidInput(fmt::format("{}: malformed JSON ({})", where, what));
  }
}

json ReadJsonFile(const std::filesystem::path& file) {
  return ParseJsonStrict(ReadInputFile(file, file.string()), file.string());
}

}  // namespace qtune::io
