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

// Under AddressSanitizer (-DQTUNE_SANITIZE=address) the allocator is ASan's: interposing malloc here would bypass
// it, and ASan's free would then be handed glibc's blocks (the test binaries crashed before main). ASan's own
// allocation hook counts instead; it sees malloc, calloc, realloc, the aligned forms and operator new alike.
#if defined(__SANITIZE_ADDRESS__)
#define QTUNE_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define QTUNE_TEST_ASAN 1
#endif
#endif

#ifdef QTUNE_TEST_ASAN
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
inline void CountAllocationHook(const volatile void*, std::size_t) { ++g_allocations; }
inline void IgnoreFreeHook(const volatile void*) {}
inline const bool g_allocation_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(CountAllocationHook, IgnoreFreeHook) != 0;
#else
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
#endif
