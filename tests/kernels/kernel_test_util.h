// Shared by the kernel tests: which kernel sets this CPU runs, random data,
// scratch, and a one-node harness that runs an op's create() for a given
// kernel set (so a test checks both which kernel was picked and its output).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "ops/op_def.h"
#include "platform/cpu_features.h"
#include "thread_pool.h"

namespace synet {

// Readable parameters in gtest/ctest listings ("avx512", not raw bytes);
// inline, so a test file with no parameterized test can include this too.
inline void PrintTo(IsaLevel isa, std::ostream* os) { *os << isa_name(isa); }

namespace test {

// The kernel sets this CPU (and this build) can run: the runtime's own detection.
inline bool cpu_runs(IsaLevel isa) {
  switch (isa) {
    case IsaLevel::kScalar: return true;
#if defined(SYNET_HAVE_X86_KERNELS)
    case IsaLevel::kAvx2:
    case IsaLevel::kAvx512: return isa_supported(isa, cpu_features());
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
    case IsaLevel::kNeon: return isa_supported(isa, cpu_features());
#endif
    default: return false;
  }
}

inline std::vector<float> randv(size_t n, std::mt19937& rng, float lo = -1.f, float hi = 1.f) {
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (float& x : v) x = d(rng);
  return v;
}

struct Scratch {
  explicit Scratch(size_t bytes) : buf(bytes / sizeof(float) + 16) {}
  void* get() { return buf.data(); }
  std::vector<float> buf;  // std::vector<float> is 16-byte aligned; kernels use unaligned loads
};

// Scratch as the arena gives it, 64-byte aligned, for kernels that rely on it
// (the attention slots).
struct AlignedScratch {
  explicit AlignedScratch(size_t bytes) : buf(bytes / sizeof(float) + 32) {}
  float* get() {
    auto a = reinterpret_cast<uintptr_t>(buf.data());
    return reinterpret_cast<float*>((a + 63) & ~uintptr_t{63});
  }
  std::vector<float> buf;
};

// Only the kernel sets this CPU and build can run are instantiated, so the
// listing shows what was really tested instead of a column of skips.
inline std::vector<IsaLevel> runnable_isas(bool include_scalar) {
  std::vector<IsaLevel> out;
  for (IsaLevel i : {IsaLevel::kScalar, IsaLevel::kAvx2, IsaLevel::kAvx512, IsaLevel::kNeon})
    if (cpu_runs(i) && (include_scalar || i != IsaLevel::kScalar)) out.push_back(i);
  return out;
}

inline const char* isa_label(IsaLevel i) { return isa_name(i); }

struct OpHarness {
  Node node;
  std::vector<std::unique_ptr<TensorInfo>> ins;
  std::vector<std::vector<float>> data;
  std::unique_ptr<TensorInfo> out = std::make_unique<TensorInfo>();
  // Outputs after the first (an op with several: MatMul's split), filled
  // by run_all().
  size_t num_outputs = 1;
  std::vector<std::unique_ptr<TensorInfo>> more_outs;

  void add(const Shape& s, std::vector<float> v, bool constant) {
    auto t = std::make_unique<TensorInfo>();
    t->name = "in" + std::to_string(ins.size());
    t->dtype = DType::kFloat32;
    t->shape = s;
    t->kind = constant ? TensorKind::kConstant : TensorKind::kInput;
    data.push_back(std::move(v));
    if (constant) t->data = reinterpret_cast<const std::byte*>(data.back().data());
    ins.push_back(std::move(t));
  }
  // An optional input left out (index -1 in a graph): MatMul's bias slot
  // before a residual.
  void add_absent() {
    ins.emplace_back();
    data.emplace_back();
  }
  // An input of another dtype (the INT8 ops' uint8 / int8): its bytes are
  // kept in a float vector, which only stores them.
  void add_bytes(const Shape& s, DType dtype, const void* bytes, size_t nbytes, bool constant) {
    std::vector<float> v((nbytes + sizeof(float) - 1) / sizeof(float));
    std::memcpy(v.data(), bytes, nbytes);
    add(s, std::move(v), constant);
    ins.back()->dtype = dtype;
  }
  // infer + create(config) + run; returns the output and the kernel's name.
  std::vector<float> run(IsaLevel isa, int threads, std::string* kernel_name) {
    auto ys = run_all(isa, threads, kernel_name);
    return ys.empty() ? std::vector<float>{} : std::move(ys[0]);
  }
  // The same for every output (num_outputs of them); empty after a failure,
  // which `ok` (when given) reports instead of an expectation failing.
  std::vector<std::vector<float>> run_all(IsaLevel isa, int threads, std::string* kernel_name, bool* ok = nullptr) {
    std::vector<const TensorInfo*> in_ptrs;
    for (auto& t : ins) in_ptrs.push_back(t.get());
    more_outs.resize(num_outputs - 1);
    std::vector<TensorInfo*> outs = {out.get()};
    for (auto& o : more_outs) {
      if (!o) o = std::make_unique<TensorInfo>();
      outs.push_back(o.get());
    }
    node.inputs.assign(ins.size(), 0);
    node.outputs.assign(outs.size(), 0);
    NodeView v{node, in_ptrs, outs};
    const OpDef* def = find_op_def(node.op);
    KernelConfig cfg;
    cfg.num_threads = threads;
    cfg.isa = isa;
    const bool inferred = def->infer(v).ok();
    auto k = inferred ? def->create(v, cfg) : Expected<std::unique_ptr<Kernel>>(Internal("infer failed"));
    if (ok != nullptr) {
      *ok = false;
    } else {
      EXPECT_TRUE(k.ok());
    }
    if (!k.ok()) return {};
    *kernel_name = (*k)->name();
    std::vector<TensorRef> in_refs(ins.size());
    for (size_t i = 0; i < ins.size(); ++i)
      if (ins[i]) in_refs[i] = {DType::kFloat32, ins[i]->shape, data[i].data()};
    std::vector<std::vector<float>> ys(outs.size());
    std::vector<TensorRef> out_refs;
    for (size_t i = 0; i < outs.size(); ++i) {
      ys[i].assign(static_cast<size_t>(outs[i]->shape.numel()), std::nanf(""));
      out_refs.push_back({DType::kFloat32, outs[i]->shape, ys[i].data()});
    }
    Scratch scratch((*k)->scratch_bytes());
    ThreadPool pool(threads);
    KernelArgs args;
    args.inputs = in_refs;
    args.outputs = out_refs;
    args.scratch = scratch.get();
    args.pool = &pool;
    const bool ran = (*k)->run(args).ok();
    if (ok != nullptr) {
      *ok = ran;
    } else {
      EXPECT_TRUE(ran);
    }
    return ys;
  }
};

inline double cosine(const std::vector<float>& x, const std::vector<float>& y) {
  double xy = 0, xx = 0, yy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    xy += static_cast<double>(x[i]) * y[i];
    xx += static_cast<double>(x[i]) * x[i];
    yy += static_cast<double>(y[i]) * y[i];
  }
  return xy / std::sqrt(xx * yy);
}

// Head-major attention operand [n·heads][rows][width] as token-major
// [n][rows][heads][width] (AttentionParams::heads), and back.
inline std::vector<float> to_token_major(const std::vector<float>& x, int64_t heads, int64_t rows, int64_t width,
                                         bool back = false) {
  std::vector<float> y(x.size());
  const int64_t n = rows * width * heads > 0 ? static_cast<int64_t>(x.size()) / (rows * width * heads) : 0;
  for (int64_t s = 0; s < n; ++s)
    for (int64_t h = 0; h < heads; ++h)
      for (int64_t i = 0; i < rows; ++i)
        for (int64_t c = 0; c < width; ++c) {
          const size_t hm = static_cast<size_t>((((s * heads + h) * rows) + i) * width + c);
          const size_t tm = static_cast<size_t>((((s * rows + i) * heads) + h) * width + c);
          if (back) {
            y[hm] = x[tm];
          } else {
            y[tm] = x[hm];
          }
        }
  return y;
}

}  // namespace test
}  // namespace synet
