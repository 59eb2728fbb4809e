// io::LoadScenario: a scenario file (data/scenarios/).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "qtune/io/data.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static qtune::fuzz::InputFile file;
  const auto& path = file.Write(data, size);
  qtune::fuzz::ExpectReaderContract([&] { (void)qtune::io::LoadScenario(path); });
  return 0;
}
