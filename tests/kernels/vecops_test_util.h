// Shared by the *_vec_test.cpp files: runs one op node through infer(),
// create() for a given kernel set and thread count, and run(), the way a
// session does, so a test checks which kernel create() picked and what it
// computed against the kScalar (reference) kernel on the same node.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/vecops.h"
#include "kernel_test_util.h"
#include "ops/op_def.h"
#include "thread_pool.h"

namespace synet::test {

class VecOpRun {
 public:
  explicit VecOpRun(OpType op) { node_.op = op; node_.name = "n"; }
  Node& node() { return node_; }

  VecOpRun& input(const Shape& s, std::vector<float> v, bool constant = false) {
    return add(DType::kFloat32, s, v.data(), v.size() * sizeof(float), constant);
  }
  VecOpRun& input_i64(const Shape& s, const std::vector<int64_t>& v) {
    return add(DType::kInt64, s, v.data(), v.size() * sizeof(int64_t), true);
  }
  VecOpRun& absent() {
    infos_.push_back(nullptr);
    bytes_.push_back({});
    return *this;
  }

  // Output 0 (float32), pre-filled with a sentinel so unwritten elements show.
  std::vector<float> run(IsaLevel isa, int threads) {
    std::vector<const TensorInfo*> in_ptrs;
    for (auto& t : infos_) in_ptrs.push_back(t.get());
    TensorInfo out;
    out.name = "y";
    TensorInfo* outs[] = {&out};
    node_.inputs.assign(infos_.size(), 0);
    node_.outputs.assign(1, 0);
    NodeView v{node_, in_ptrs, outs};
    const OpDef* def = find_op_def(node_.op);
    if (def == nullptr) {
      ADD_FAILURE() << "no OpDef";
      return {};
    }
    Status st = def->infer(v);
    EXPECT_TRUE(st.ok()) << st.to_string();
    if (!st.ok()) return {};
    KernelConfig cfg;
    cfg.num_threads = threads;
    cfg.isa = isa;
    auto k = def->create(v, cfg);
    EXPECT_TRUE(k.ok()) << k.status().to_string();
    if (!k.ok()) return {};
    kernel_name_ = (*k)->name();
    std::vector<TensorRef> in(infos_.size());
    for (size_t i = 0; i < infos_.size(); ++i) {
      if (!infos_[i]) continue;
      in[i] = {infos_[i]->dtype, infos_[i]->shape, bytes_[i].data()};
    }
    std::vector<float> y(static_cast<size_t>(out.shape.numel()), -12345.f);
    TensorRef out_ref{DType::kFloat32, out.shape, y.data()};
    // Scratch with a guard zone: the kernel must stay inside scratch_bytes().
    const size_t sb = (*k)->scratch_bytes();
    std::vector<float> scratch(sb / sizeof(float) + 64, 777.f);
    ThreadPool pool(threads);
    KernelArgs args;
    args.inputs = in;
    args.outputs = std::span<const TensorRef>(&out_ref, 1);
    args.scratch = scratch.data();
    args.pool = &pool;
    st = (*k)->run(args);
    EXPECT_TRUE(st.ok()) << st.to_string();
    for (size_t i = (sb + sizeof(float) - 1) / sizeof(float); i < scratch.size(); ++i)
      if (scratch[i] != 777.f) {
        ADD_FAILURE() << "scratch written past scratch_bytes() = " << sb;
        break;
      }
    return y;
  }
  const std::string& kernel_name() const { return kernel_name_; }

 private:
  VecOpRun& add(DType t, const Shape& s, const void* data, size_t n, bool constant) {
    auto info = std::make_unique<TensorInfo>();
    info->name = std::to_string(infos_.size());  // (a "x" prefix trips GCC 12's -Wrestrict false positive)
    info->dtype = t;
    info->shape = s;
    info->kind = constant ? TensorKind::kConstant : TensorKind::kInput;
    std::vector<std::byte> b(n + 16);
    if (n) std::memcpy(b.data(), data, n);
    bytes_.push_back(std::move(b));
    if (constant) info->data = bytes_.back().data();
    infos_.push_back(std::move(info));
    return *this;
  }

  Node node_;
  std::vector<std::unique_ptr<TensorInfo>> infos_;
  std::vector<std::vector<std::byte>> bytes_;
  std::string kernel_name_;
};

// The optimized kernel sets this CPU runs (kScalar is the reference).
inline std::vector<IsaLevel> vec_isas() { return runnable_isas(false); }

// For tests of the VecOps tables themselves: kScalar stands for the portable
// 1-lane build, followed by every SIMD set this CPU runs.
inline std::vector<IsaLevel> table_params() {
  std::vector<IsaLevel> t = {IsaLevel::kScalar};
  for (IsaLevel i : vec_isas()) t.push_back(i);
  return t;
}
inline const VecOps& table(IsaLevel isa) { return isa == IsaLevel::kScalar ? vec_ops_portable() : *vec_ops(isa); }
inline std::string table_label(const ::testing::TestParamInfo<IsaLevel>& i) {
  return i.param == IsaLevel::kScalar ? std::string("portable") : std::string(isa_name(i.param));
}

inline bool same_float(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// Every element equal (NaN matches NaN; -0 matches +0).
inline void expect_equal(const std::vector<float>& got, const std::vector<float>& want, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  size_t bad = 0;
  for (size_t i = 0; i < got.size(); ++i)
    if (!same_float(got[i], want[i]) && ++bad <= 3)
      ADD_FAILURE() << what << ": [" << i << "] got " << got[i] << " want " << want[i];
  EXPECT_EQ(bad, 0u) << what;
}

// |got - want| <= abs + rel * |want| everywhere (NaN only where want is NaN).
inline double expect_close(const std::vector<float>& got, const std::vector<float>& want, double rel, double abs,
                           const std::string& what) {
  EXPECT_EQ(got.size(), want.size()) << what;
  double worst = 0;
  size_t bad = 0;
  for (size_t i = 0; i < got.size() && i < want.size(); ++i) {
    if (std::isnan(want[i]) || std::isnan(got[i])) {
      if (!(std::isnan(want[i]) && std::isnan(got[i])) && ++bad <= 3)
        ADD_FAILURE() << what << ": [" << i << "] got " << got[i] << " want " << want[i];
      continue;
    }
    const double err = std::fabs(static_cast<double>(got[i]) - want[i]);
    const double tol = abs + rel * std::fabs(static_cast<double>(want[i]));
    worst = std::max(worst, err / tol);
    if (!(err <= tol) && ++bad <= 3)
      ADD_FAILURE() << what << ": [" << i << "] got " << got[i] << " want " << want[i] << " (err " << err << ")";
  }
  EXPECT_EQ(bad, 0u) << what;
  return worst;  // fraction of the tolerance used, for calibrating
}

inline void expect_bitwise(const std::vector<float>& a, const std::vector<float>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0) << what << ": thread count changed bits";
}

class VecIsaTest : public ::testing::TestWithParam<IsaLevel> {
 protected:
  // "softmax_f32__avx512" for a set, checked against what create() picked.
  void expect_kernel(const VecOpRun& r, const std::string& prefix) {
    EXPECT_EQ(r.kernel_name(), prefix + "__" + isa_name(GetParam()));
  }
};

inline std::string isa_param_name(const ::testing::TestParamInfo<IsaLevel>& i) { return isa_name(i.param); }

}  // namespace synet::test
