#include "platform/large_buffer.h"

#include <cstdint>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace synet {

namespace {

constexpr size_t kPage = 4096;

size_t round_up(size_t n, size_t a) { return (n + a - 1) / a * a; }

}  // namespace

void* large_buffer_alloc(size_t bytes) {
#if defined(__linux__)
  if (bytes >= kLargeBufferMin) {
    const size_t len = round_up(bytes, kPage);
    // Over-map by the alignment, then unmap the unaligned head and the tail.
    void* raw = ::mmap(nullptr, len + kLargeBufferMin, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED) throw std::bad_alloc();
    const auto base = reinterpret_cast<uintptr_t>(raw);
    const uintptr_t aligned = round_up(base, kLargeBufferMin);
    if (aligned > base) ::munmap(raw, aligned - base);
    const uintptr_t end = base + len + kLargeBufferMin;
    if (end > aligned + len) ::munmap(reinterpret_cast<void*>(aligned + len), end - (aligned + len));
    // A hint: without THP support the buffer simply keeps 4 KiB pages.
    (void)::madvise(reinterpret_cast<void*>(aligned), len, MADV_HUGEPAGE);
    return reinterpret_cast<void*>(aligned);
  }
#endif
  return ::operator new[](bytes == 0 ? 1 : bytes, std::align_val_t(64));
}

void large_buffer_free(void* p, size_t bytes) noexcept {
  if (p == nullptr) return;
#if defined(__linux__)
  if (bytes >= kLargeBufferMin) {
    ::munmap(p, round_up(bytes, kPage));
    return;
  }
#endif
  ::operator delete[](p, std::align_val_t(64));
}

}  // namespace synet
