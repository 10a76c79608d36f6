// Test harness for single compute ops: builds one node with hand-made
// tensors, runs infer(), create() and Kernel::run() the way the executor
// would, and hands back the outputs.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "ops/op_def.h"
#include "thread_pool.h"

namespace synet::testing {

class OpTest {
 public:
  explicit OpTest(OpType op, std::string name = "test_node") {
    node_.op = op;
    node_.name = std::move(name);
  }

  Node& node() { return node_; }

  // Adds a float32 input; constant inputs are visible to infer().
  OpTest& input(const Shape& s, const std::vector<float>& data, bool constant = false) {
    return add(DType::kFloat32, s, data.data(), data.size() * sizeof(float), constant);
  }
  OpTest& input_i64(const Shape& s, const std::vector<int64_t>& data, bool constant = true) {
    return add(DType::kInt64, s, data.data(), data.size() * sizeof(int64_t), constant);
  }
  // An input of any dtype without data (for dtype/shape error tests).
  OpTest& input_meta(DType t, const Shape& s) {
    std::vector<std::byte> bytes(static_cast<size_t>(s.numel()) * dtype_size(t));
    return add(t, s, bytes.data(), bytes.size(), false);
  }
  OpTest& absent() {
    infos_.push_back(nullptr);
    data_.push_back(nullptr);
    return *this;
  }
  OpTest& outputs(size_t n) {
    num_outputs_ = n;
    return *this;
  }

  Status infer() {
    out_infos_.clear();
    for (size_t i = 0; i < num_outputs_; ++i) {
      auto t = std::make_unique<TensorInfo>();
      t->name = "out" + std::to_string(i);
      out_infos_.push_back(std::move(t));
    }
    const OpDef* def = find_op_def(node_.op);
    if (def == nullptr) return Internal("no OpDef");
    return def->infer(view());
  }

  const TensorInfo& out_info(size_t i = 0) const { return *out_infos_[i]; }

  // After infer().
  uint64_t macs() {
    const OpDef* def = find_op_def(node_.op);
    return def->macs ? def->macs(view()) : 0;
  }

  // infer + create + run. Outputs are pre-filled with NaN so unwritten
  // elements show up.
  Status run(int threads = 1) {
    Status s = infer();
    if (!s.ok()) return s;
    const OpDef* def = find_op_def(node_.op);
    KernelConfig cfg;
    cfg.num_threads = threads;
    auto k = def->create(view(), cfg);
    if (!k.ok()) return k.status();
    kernel_name_ = (*k)->name();
    std::vector<TensorRef> in(infos_.size()), out(out_infos_.size());
    for (size_t i = 0; i < infos_.size(); ++i) {
      if (infos_[i] == nullptr) continue;
      in[i].dtype = infos_[i]->dtype;
      in[i].shape = infos_[i]->shape;
      in[i].data = data_[i]->data();
    }
    outputs_.assign(out_infos_.size(), {});
    for (size_t i = 0; i < out_infos_.size(); ++i) {
      outputs_[i].assign(static_cast<size_t>(out_infos_[i]->shape.numel()), std::nanf(""));
      out[i].dtype = out_infos_[i]->dtype;
      out[i].shape = out_infos_[i]->shape;
      out[i].data = outputs_[i].data();
    }
    std::vector<std::byte> scratch((*k)->scratch_bytes() + 64);
    ThreadPool pool(threads);
    KernelArgs args;
    args.inputs = in;
    args.outputs = out;
    args.scratch = scratch.data();
    args.pool = &pool;
    return (*k)->run(args);
  }

  const std::vector<float>& out(size_t i = 0) const { return outputs_[i]; }
  const std::string& kernel_name() const { return kernel_name_; }

 private:
  OpTest& add(DType t, const Shape& s, const void* bytes, size_t nbytes, bool constant) {
    auto info = std::make_unique<TensorInfo>();
    info->name = "in" + std::to_string(infos_.size());
    info->dtype = t;
    info->shape = s;
    info->kind = constant ? TensorKind::kConstant : TensorKind::kInput;
    auto buf = std::make_unique<std::vector<std::byte>>(nbytes + 8);
    if (nbytes) std::memcpy(buf->data(), bytes, nbytes);
    if (constant) info->data = buf->data();
    infos_.push_back(std::move(info));
    data_.push_back(std::move(buf));
    return *this;
  }

  NodeView view() {
    in_ptrs_.clear();
    out_ptrs_.clear();
    for (auto& p : infos_) in_ptrs_.push_back(p.get());
    for (auto& p : out_infos_) out_ptrs_.push_back(p.get());
    node_.inputs.assign(infos_.size(), 0);
    node_.outputs.assign(out_infos_.size(), 0);
    return NodeView{node_, in_ptrs_, out_ptrs_};
  }

  Node node_;
  std::vector<std::unique_ptr<TensorInfo>> infos_;
  std::vector<std::unique_ptr<std::vector<std::byte>>> data_;
  std::vector<std::unique_ptr<TensorInfo>> out_infos_;
  std::vector<const TensorInfo*> in_ptrs_;
  std::vector<TensorInfo*> out_ptrs_;
  std::vector<std::vector<float>> outputs_;
  size_t num_outputs_ = 1;
  std::string kernel_name_;
};

inline std::vector<float> random_floats(size_t n, uint32_t seed, float lo = -1.f, float hi = 1.f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (float& x : v) x = d(rng);
  return v;
}

inline void expect_near_all(const std::vector<float>& got, const std::vector<double>& want, double rel = 1e-4,
                            double abs = 1e-5) {
  ASSERT_EQ(got.size(), want.size());
  size_t bad = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    const double tol = abs + rel * std::fabs(want[i]);
    if (!(std::fabs(static_cast<double>(got[i]) - want[i]) <= tol)) {
      if (++bad <= 5) ADD_FAILURE() << "index " << i << ": got " << got[i] << ", want " << want[i];
    }
  }
  EXPECT_EQ(bad, 0u) << "mismatching elements";
}

inline void expect_bit_identical(const std::vector<float>& a, const std::vector<float>& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
}

// The error is not OK and its message mentions every fragment.
inline void expect_error(const Status& s, std::initializer_list<const char*> fragments) {
  ASSERT_FALSE(s.ok()) << "expected an error";
  for (const char* f : fragments)
    EXPECT_NE(s.message().find(f), std::string::npos) << "message '" << s.message() << "' lacks '" << f << "'";
}

}  // namespace synet::testing
