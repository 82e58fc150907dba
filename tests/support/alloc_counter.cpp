// Interposes glibc's malloc family so that every heap allocation, through operator new or
// through Eigen's aligned_malloc (which calls std::malloc directly), is counted.
#include "support/alloc_counter.hpp"

#include <cstddef>

namespace pnmpc::test {
std::atomic<long>& allocationCount() noexcept {
  static std::atomic<long> count{0};
  return count;
}
}  // namespace pnmpc::test

#if defined(__SANITIZE_ADDRESS__)
#define PNMPC_NO_MALLOC_INTERPOSE 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define PNMPC_NO_MALLOC_INTERPOSE 1
#endif
#endif

#ifndef PNMPC_NO_MALLOC_INTERPOSE
namespace pnmpc::test {
bool allocationCountingAvailable() noexcept { return true; }
}  // namespace pnmpc::test

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

static inline void pnmpcCountOne() {
  pnmpc::test::allocationCount().fetch_add(1, std::memory_order_relaxed);
}
void* malloc(std::size_t size) {
  pnmpcCountOne();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  pnmpcCountOne();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  pnmpcCountOne();
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t align, std::size_t size) {
  pnmpcCountOne();
  return __libc_memalign(align, size);
}
void* memalign(std::size_t align, std::size_t size) {
  pnmpcCountOne();
  return __libc_memalign(align, size);
}
int posix_memalign(void** out, std::size_t align, std::size_t size) {
  pnmpcCountOne();
  *out = __libc_memalign(align, size);
  return *out ? 0 : 12;  // ENOMEM
}
}
#else
namespace pnmpc::test {
bool allocationCountingAvailable() noexcept { return false; }
}  // namespace pnmpc::test
#endif
