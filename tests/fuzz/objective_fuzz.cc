// problems::LoadObjective: objective files of every kind (data/objective/: j, weighted sums, flip-margin blocks).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "qtune/problems/objective.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static qtune::fuzz::InputFile file;
  const auto& path = file.Write(data, size);
  qtune::fuzz::ExpectReaderContract([&] { (void)qtune::problems::LoadObjective(path); });
  return 0;
}
