// Load-time memory for big, long-lived buffers: packed weights and the
// session arena. One of 2 MiB or more gets a mapping of its own, aligned to
// 2 MiB and marked MADV_HUGEPAGE (Linux, where transparent huge pages are
// often "madvise" only, as on Debian), so the kernel can back it with 2 MiB
// pages. A run streams all of a model's packed weights (vit_b16: ~350 MB);
// with 4 KiB pages each page is a TLB miss, and under a hypervisor each miss
// a two-level page walk. Smaller buffers come from the heap, 64-byte aligned.
// Never called while a session runs.
#pragma once

#include <cstddef>

namespace synet {

// 64-byte aligned (2 MiB when bytes >= kLargeBufferMin); throws
// std::bad_alloc when the memory is not there (load time only).
void* large_buffer_alloc(size_t bytes);
// Frees what large_buffer_alloc(bytes) returned; p may be null.
void large_buffer_free(void* p, size_t bytes) noexcept;

constexpr size_t kLargeBufferMin = size_t{2} << 20;

}  // namespace synet
