// Text from an input in an error message. Every qtune::InvalidInput message is one line (error.h); a key, a name or
// a value echoed from a file may hold a newline (which would split the message) or an escape sequence (which would
// reach the terminal as it is).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace qtune {

// `text` with control characters escaped (\n, \t, \r, else \xNN) and cut after `max_bytes` bytes with "..."
// (never inside a UTF-8 sequence). Printable text no longer than `max_bytes` comes back unchanged.
std::string Printable(std::string_view text, std::size_t max_bytes = 60);

}  // namespace qtune
