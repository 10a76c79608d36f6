// Packed INT8 GEMM driver (portable glue; the micro-kernels live in
// kernels/<isa>/qgemm_<isa>.cpp and follow the ABI in ref/qgemm_ref.h, which
// also states the quantisation scheme and the exact requantisation).
//
//   C[M,N] = requant( W[M,K] (int8) x (B[K,N] (uint8) - zb) )
//
// W (weights) is packed once at load (qgemm_pack_weights), together with the
// zero-point correction row_offset[m] = -(zb - bias_b) * sum_k W[m][k], where
// bias_b is what the kernel's B packing subtracts (0, or 128 for sdot); the
// micro-kernels then sum raw products only. B (activations, N = pixels
// contiguous as in NCHW) is packed per run, one [kc/4][NR][4] panel at a time,
// from a raw matrix or through a pack callback (implicit-GEMM convolution).
//
// Blocking (from the CPU's cache sizes, as sgemm): kc so that one kc x NR B
// panel fills at most half of L1 while MR x kc weight panels stream past it;
// mc so an mc x kc weight block fits in half of L2. When K needs several kc
// blocks the int32 sums live in a tile-major accumulator in the scratch
// between blocks; otherwise each tile goes from registers through a per-thread
// tile straight into the epilogue. Threads split N (even shares of C tiles,
// common/tile_split.h) or M panels when N is narrow; everything is integer until the epilogue,
// which is per element, so results are identical for any thread count and
// equal the scalar reference bit for bit.
//
// Kernel choice inside a set: avx512 uses VNNI (vpdpbusd) when the CPU has it,
// else AVX-512BW pmaddwd; avx2 uses AVX-VNNI when present, else pmaddwd; neon
// uses sdot with dotprod, else smull/sadalp. `allow_dot = false` forces the
// fallback inside the set (tests, and reproducing a CPU without the feature).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <vector>

#include "platform/cpu_features.h"
#include "platform/large_buffer.h"
#include "ref/qgemm_ref.h"

namespace synet {

#if defined(SYNET_HAVE_X86_KERNELS)
const QgemmUkernel& qgemm_ukernel_avx512_vnni();  // kernels/avx512/qgemm_avx512.cpp
const QgemmUkernel& qgemm_ukernel_avx512bw();     // same file, pmaddwd
const QgemmUkernel& qgemm_ukernel_avx2();         // kernels/avx2/qgemm_avx2.cpp
const QgemmUkernel& qgemm_ukernel_avx_vnni();     // kernels/avx2/qgemm_avx_vnni.cpp (-mavxvnni)
QgemmWindowPackFn qgemm_window_pack_avx512();     // kernels/avx512/qwindow_pack_avx512.cpp (nr % 16 == 0, <= 64)
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
const QgemmUkernel& qgemm_ukernel_neon();     // kernels/neon/qgemm_neon.cpp
const QgemmUkernel& qgemm_ukernel_neondot();  // kernels/neondot/qgemm_neondot.cpp
#endif

// The micro-kernel for `isa` on `cpu` (nullptr: no sub-features); the portable
// one for kScalar or a set not compiled in. The caller checked isa_supported.
const QgemmUkernel& qgemm_ukernel(IsaLevel isa, const CpuFeatures* cpu, bool allow_dot = true);

struct QgemmPlan {
  QgemmUkernel uk;
  int64_t m = 0, n = 0, k = 0;
  int64_t k4 = 0;  // ceil(K / 4): k groups of the packed layouts
  int64_t kc = 0;  // K block, a multiple of 4
  int64_t mc = 0;  // M block (multiple of MR)
  int threads = 1;  // scratch slots; run() uses at most this many threads
  bool split_k() const { return kc < k4 * 4; }
  size_t scratch_bytes() const;  // per run, 64-byte aligned by the caller
};

// cpu may be nullptr (default cache sizes, no sub-features).
QgemmPlan qgemm_plan(IsaLevel isa, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k, int num_threads,
                     bool allow_dot = true);
// The same for a given micro-kernel (tests: a kernel with the default caches).
QgemmPlan qgemm_plan(const QgemmUkernel& uk, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k,
                     int num_threads);

// 64-byte aligned bytes for packed weights (owned by a kernel); from 2 MiB
// up on huge pages where the OS has them (platform/large_buffer.h).
struct AlignedBytes {
  struct Free {
    size_t bytes = 0;
    void operator()(std::byte* p) const { large_buffer_free(p, bytes); }
  };
  std::unique_ptr<std::byte[], Free> ptr;
  size_t size = 0;
  explicit AlignedBytes(size_t n = 0)
      : ptr(n ? static_cast<std::byte*>(large_buffer_alloc(n)) : nullptr, Free{n}), size(n) {}
  std::byte* data() const { return ptr.get(); }
};

// Weights packed for one plan's micro-kernel, with the zero-point correction
// for the activation zero point they were packed for.
struct QgemmWeights {
  AlignedBytes packed;               // ceil(M/MR) panels over all of K
  std::vector<int32_t> row_offset;   // [ceil(M/MR) * MR]
};

// W: [M, ldw] int8. b_zp: the zero point of the B operand (uint8).
QgemmWeights qgemm_pack_weights(const QgemmPlan& plan, const int8_t* w, int64_t ldw, int32_t b_zp);

// Fills B rows k [k0, k0+kc) x columns [col0, col0+nr) as [kc][nr] uint8
// (row-major, stride nr); the values past column N do not matter. Lets a
// caller form B on the fly (implicit-GEMM convolution gathers im2col columns
// straight into it, so the im2col matrix never exists).
using QgemmPackBFn = void (*)(const void* ctx, int64_t col0, int64_t k0, int64_t kc, int nr, uint8_t* dst);

struct QgemmB {
  const uint8_t* data = nullptr;  // element (k, n) at data[k*ld + n], or data[n*ld + k] with trans
  int64_t ld = 0;
  bool trans = false;
  QgemmPackBFn pack = nullptr;  // when set, used instead of data
  const void* pack_ctx = nullptr;
  // When set and the micro-kernel's set has a window packer, used instead of
  // `pack` (which must describe the same B for the other sets).
  const QgemmWindowB* window = nullptr;
};

// Never allocates; scratch holds plan.scratch_bytes() (64-byte aligned).
void qgemm_run(const QgemmPlan& plan, const QgemmWeights& w, const QgemmB& b, const QgemmEpilogue& ep, void* scratch,
               ThreadPool* pool);

// One thread's share: M panels [p0, p1) x N panels [q0, q1), all of K, on the
// calling thread, for callers running their own parallel_for over several
// GEMMs (convolution groups). `slot` holds qgemm_slot_bytes(plan); with
// split_k() `acc` is the plan's tile-major accumulator (qgemm_acc_bytes).
size_t qgemm_slot_bytes(const QgemmPlan& plan);
size_t qgemm_acc_bytes(const QgemmPlan& plan);
void qgemm_run_range(const QgemmPlan& plan, const QgemmWeights& w, const QgemmB& b, const QgemmEpilogue& ep,
                     void* slot, int32_t* acc, int64_t p0, int64_t p1, int64_t q0, int64_t q1);

}  // namespace synet
