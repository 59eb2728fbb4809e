// Shared by the libFuzzer harnesses of tests/fuzz (docs/fuzzing.md): an input as a file for the readers that take
// a path, and the readers' contract as a check. Every harness feeds one input to one reader; the reader must
// return or throw qtune::InvalidInput with a non-empty one-line message. Anything else (another exception, a
// crash, a sanitizer report, a hang, runaway memory) is a finding: the harness aborts so libFuzzer keeps it.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "qtune/core/error.h"

namespace qtune::fuzz {

// An in-memory file (memfd) rewritten for every input, named by its /proc/self/fd path: the readers open it as
// they open any file, and nothing touches the disk.
class InputFile {
 public:
  InputFile() : fd_(memfd_create("qtune-fuzz-input", 0)) {
    if (fd_ < 0) {
      std::perror("memfd_create");
      std::abort();
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  const std::string& Write(const std::uint8_t* data, std::size_t size) {
    if (ftruncate(fd_, 0) != 0 || (size > 0 && pwrite(fd_, data, size, 0) != static_cast<ssize_t>(size))) {
      std::perror("writing the memfd");
      std::abort();
    }
    return path_;
  }

 private:
  int fd_;
  std::string path_;
};

// Runs `read`: returning is fine, qtune::InvalidInput must carry a one-line message, anything else aborts.
template <class F>
void ExpectReaderContract(F&& read) {
  try {
    read();
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    if (what.empty() || what.find('\n') != std::string::npos) {
      std::fprintf(stderr, "reader contract: the message is not one non-empty line: [%s]\n", what.c_str());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "reader contract: an exception that is not qtune::InvalidInput: %s\n", e.what());
    std::abort();
  }
}

}  // namespace qtune::fuzz
