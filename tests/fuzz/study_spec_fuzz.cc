// study::ParseStudySpec: a study specification (data/studies/), from its text.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "qtune/study/study.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  qtune::fuzz::ExpectReaderContract([&] { (void)qtune::study::ParseStudySpec(text, "fuzz input"); });
  return 0;
}
