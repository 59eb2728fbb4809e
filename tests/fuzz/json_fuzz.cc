// json::ParseStrict, the JSON reader under every input file: duplicate keys and deep nesting are InvalidInput.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "qtune/json/reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  qtune::fuzz::ExpectReaderContract([&] { (void)qtune::json::ParseStrict(text, "fuzz input"); });
  return 0;
}
