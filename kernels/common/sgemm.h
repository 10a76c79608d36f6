// Packed FP32 GEMM driver (portable glue; the micro-kernels live in
// kernels/<isa>/sgemm_<isa>.cpp and follow the ABI in ref/sgemm_ref.h).
//
// C[M,N] = A[M,K] · B[K,N] (+ SgemmEpilogue). Either operand may be packed
// once ahead of time (constant weights: sgemm_pack_a / sgemm_pack_b) or given
// raw, in which case the driver packs the block it is about to use into
// per-thread scratch, where it stays hot in cache.
//
// Packed layouts are panel-major over the full K: A is ceil(M/MR) panels of
// [K][MR], B is ceil(N/NR) panels of [K][NR], zero-padded past the edge. Any
// K block [k0, k0+kc) of a panel is then contiguous, so packing does not
// depend on the cache blocking.
//
// Blocking (from the CPU's real cache sizes): kc so that one kc x NR B panel
// stays in half of L1 while the MR x kc A panels stream past it; mc so that
// an mc x kc A block fits in half of L2. Threads split N (even shares of C
// tiles, common/tile_split.h) or M panels when N is narrow; every C element is summed over K in the
// same order whatever the split, so results are bit-identical for any thread
// count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>

#include "platform/cpu_features.h"
#include "platform/large_buffer.h"
#include "ref/sgemm_ref.h"

namespace synet {

class ThreadPool;

// The micro-kernel for `isa`; the portable one when the set is not compiled
// into this binary. The caller has checked that the CPU supports `isa`.
const SgemmUkernel& sgemm_ukernel(IsaLevel isa);

#if defined(SYNET_HAVE_X86_KERNELS)
const SgemmUkernel& sgemm_ukernel_avx2();    // kernels/avx2/sgemm_avx2.cpp
const SgemmUkernel& sgemm_ukernel_avx512();  // kernels/avx512/sgemm_avx512.cpp
const SgemmUkernel& sgemm_ukernel_avx512_narrow();  // 12x32, for narrow N
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
const SgemmUkernel& sgemm_ukernel_neon();  // kernels/neon/sgemm_neon.cpp
#endif

struct SgemmPlan {
  SgemmUkernel uk;
  int64_t m = 0, n = 0, k = 0;
  int64_t kc = 0;  // K block
  int64_t mc = 0;  // M block (multiple of MR)
  int threads = 1;  // scratch slots; run() uses at most this many threads
  // Per-run scratch for operands given raw (64-byte aligned, per thread).
  size_t scratch_bytes() const;
  size_t packed_a_floats() const;
  size_t packed_b_floats() const;
};

// A set may carry a second micro-kernel with narrower NR for small N; the
// plan takes whichever wastes fewer multiplies on edge padding (nullptr
// when the set has only one).
const SgemmUkernel* sgemm_ukernel_narrow(IsaLevel isa);

// cpu may be nullptr (conservative default cache sizes). Where the set has
// a narrow kernel, the one that computes fewer padded multiplies is used.
SgemmPlan sgemm_plan(IsaLevel isa, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k, int num_threads);
// For a linear layer: A the activations, packed per run, B the weights,
// packed at load (also the pixel-major convolution: A its packed im2col).
// The same micro-kernel as sgemm_plan, with K blocks sized for a B panel
// streamed from L2 (a quarter of it, at most 1024 deep) instead of held in
// L1; see sgemm.cpp.
SgemmPlan sgemm_plan_linear(IsaLevel isa, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k, int num_threads);
// The same blocking for a micro-kernel chosen already.
SgemmPlan sgemm_plan_linear_for(const SgemmUkernel& uk, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k,
                                int num_threads);
// The plan (cache blocking, scratch) for a micro-kernel chosen already.
SgemmPlan sgemm_plan_for(const SgemmUkernel& uk, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k,
                         int num_threads);

// A is [M,K] with row stride lda, or with trans its transpose: element (i,p)
// at a[p*lda + i]. dst holds packed_a_floats(). Likewise B (element (p,j) at
// b[p*ldb + j], or b[j*ldb + p] with trans), scaled by `scale` (Gemm's alpha).
void sgemm_pack_a(const SgemmPlan& plan, const float* a, int64_t lda, bool trans, float* dst);
void sgemm_pack_b(const SgemmPlan& plan, const float* b, int64_t ldb, bool trans, float scale, float* dst);

// Fills one B panel: columns [col0, col0+nr) x k [k0, k0+kc) as [k][nr],
// zero past column N. Lets a caller form B on the fly (implicit-GEMM
// convolution packs im2col columns straight into the panel, so the im2col
// matrix never exists).
using SgemmPackBFn = void (*)(const void* ctx, int64_t col0, int64_t k0, int64_t kc, int nr, float* dst);

struct SgemmOperand {
  const float* data = nullptr;
  int64_t ld = 0;        // raw operands only
  bool trans = false;    // raw operands only
  bool packed = false;   // data is the output of sgemm_pack_a / sgemm_pack_b
  // B only: when set, the driver calls pack_b(pack_ctx, ...) instead of
  // reading `data` (which is then unused).
  SgemmPackBFn pack_b = nullptr;
  const void* pack_ctx = nullptr;
  // A only, raw and trans: read in place by the micro-kernel (its
  // fn_strided_a, which the caller has checked the plan's kernel has),
  // with no per-run packing and no scratch.
  bool in_place = false;
};

// Never allocates; scratch holds plan.scratch_bytes() (64-byte aligned).
void sgemm_run(const SgemmPlan& plan, const SgemmOperand& a, const SgemmOperand& b, float* c, int64_t ldc,
               const SgemmEpilogue& ep, void* scratch, ThreadPool* pool);

// C as column windows of the product, each in a buffer of its own: window w
// holds columns [col0[w], col0[w + 1]) with row stride ld[w] (MatMul's split
// outputs, the Q, K and V of one projection). The micro-kernel stores whole
// tiles, so every window but the last must be a whole number of NR-column
// panels: sgemm_windows_fit says whether that holds for this plan (and the
// rest of the layout is sane; `data` is not looked at); sgemm_run_windows
// requires it.
struct SgemmColumnWindows {
  static constexpr int kMax = 8;
  int count = 0;
  int64_t col0[kMax + 1] = {};  // col0[count] = N
  float* data[kMax] = {};
  int64_t ld[kMax] = {};
};
bool sgemm_windows_fit(const SgemmPlan& plan, const SgemmColumnWindows& w);
void sgemm_run_windows(const SgemmPlan& plan, const SgemmOperand& a, const SgemmOperand& b,
                       const SgemmColumnWindows& c, const SgemmEpilogue& ep, void* scratch, ThreadPool* pool);

// One thread's share: M panels [p0, p1) x N panels [q0, q1) (panels of MR
// rows / NR columns), all of K, on the calling thread. `slot` holds
// slot_bytes() (64-byte aligned); for callers that run their own
// parallel_for over several GEMMs at once (Winograd's 36).
size_t sgemm_slot_bytes(const SgemmPlan& plan);
void sgemm_run_range(const SgemmPlan& plan, const SgemmOperand& a, const SgemmOperand& b, float* c, int64_t ldc,
                     const SgemmEpilogue& ep, void* slot, int64_t p0, int64_t p1, int64_t q0, int64_t q1);

// 64-byte aligned float storage for packed weights (owned by a kernel); from
// 2 MiB up on huge pages where the OS has them (platform/large_buffer.h).
struct AlignedFloats {
  struct Free {
    size_t bytes = 0;
    void operator()(float* p) const { large_buffer_free(p, bytes); }
  };
  std::unique_ptr<float[], Free> ptr;
  size_t size = 0;
  explicit AlignedFloats(size_t n = 0)
      : ptr(n ? static_cast<float*>(large_buffer_alloc(n * sizeof(float))) : nullptr, Free{n * sizeof(float)}),
        size(n) {}
  float* data() const { return ptr.get(); }
};

}  // namespace synet
