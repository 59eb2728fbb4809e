// A fuzz harness without libFuzzer: runs its LLVMFuzzerTestOneInput on every file named on the command line
// (directories: every regular file under them, in path order). ctest replays the seed corpus of each harness
// this way in every build (tests/fuzz/CMakeLists.txt), so the harnesses keep compiling against the readers they
// test and every shipped input keeps meeting the reader contract, also under the sanitizers; libFuzzer, clang
// and scripts/fuzz.sh are for the search itself (docs/fuzzing.md). A harness aborts on a broken contract; an
// argument that is neither a file nor a directory, or no input at all, is an error here.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const fs::path arg(argv[i]);
    std::error_code ec;
    if (fs::is_regular_file(arg, ec)) {
      inputs.push_back(arg);
    } else if (fs::is_directory(arg, ec)) {
      for (const auto& entry : fs::recursive_directory_iterator(arg))
        if (entry.is_regular_file()) inputs.push_back(entry.path());
    } else {
      std::fprintf(stderr, "replay: %s is neither a file nor a directory\n", argv[i]);
      return 2;
    }
  }
  std::sort(inputs.begin(), inputs.end());
  if (inputs.empty()) {
    std::fprintf(stderr, "replay: no input (give files or directories)\n");
    return 2;
  }
  for (const fs::path& p : inputs) {
    std::ifstream in(p, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::printf("replay: %zu inputs met the reader contract\n", inputs.size());
  return 0;
}
