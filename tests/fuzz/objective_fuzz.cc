// problems::LoadObjectiveSettings: the objective's settings (data/objective/j.json). Kept to the one call, so that
// it is easy to point at the redesigned objective reader.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "qtune/problems/tuning.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static qtune::fuzz::InputFile file;
  const auto& path = file.Write(data, size);
  qtune::fuzz::ExpectReaderContract([&] { (void)qtune::problems::LoadObjectiveSettings(path); });
  return 0;
}
