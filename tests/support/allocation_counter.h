// Counts every heap allocation in the test binary that includes this header (include it in exactly one file of
// that binary): the no-allocation tests read g_allocations around the code under test.
//
// Counted at the C level: malloc, calloc, realloc, aligned_alloc, posix_memalign and memalign are interposed
// (glibc, which exports the __libc_* entry points), so Eigen's dynamic matrices and LAPACKE's workspaces, which
// call malloc directly, are seen as well as operator new (libstdc++'s operator new calls malloc).
#pragma once

#include <atomic>
#include <cerrno>
#include <cstddef>

inline std::atomic<long> g_allocations{0};

extern "C" {
void* __libc_malloc(std::size_t n);
void* __libc_calloc(std::size_t count, std::size_t n);
void* __libc_realloc(void* p, std::size_t n);
void* __libc_memalign(std::size_t alignment, std::size_t n);

void* malloc(std::size_t n) {
  ++g_allocations;
  return __libc_malloc(n);
}
void* calloc(std::size_t count, std::size_t n) {
  ++g_allocations;
  return __libc_calloc(count, n);
}
void* realloc(void* p, std::size_t n) {
  ++g_allocations;
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  ++g_allocations;
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  ++g_allocations;
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  ++g_allocations;
  void* p = __libc_memalign(alignment, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
}
