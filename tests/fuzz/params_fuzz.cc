// io::LoadParameterSet: a parameter file (data/params/, docs/model.md "Parameter files"). A file that loads must
// also survive SaveParameterSet and load again to the same set (what `qtune optimize` writes, `evaluate` reads).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "fuzz_support.h"
#include "qtune/io/data.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static qtune::fuzz::InputFile file, saved;
  const auto& path = file.Write(data, size);
  qtune::fuzz::ExpectReaderContract([&] {
    const qtune::sim::ParameterSet set = qtune::io::LoadParameterSet(path);
    const auto& out = saved.Write(nullptr, 0);
    qtune::io::SaveParameterSet(set, out);
    const qtune::sim::ParameterSet again = qtune::io::LoadParameterSet(out);
    if (again.controller != set.controller || again.values != set.values || again.name != set.name ||
        again.source != set.source) {
      std::fprintf(stderr, "round trip: the saved parameter set loads differently\n");
      std::abort();
    }
  });
  return 0;
}
