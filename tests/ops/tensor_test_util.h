// Test harness for single tensor ops: builds a node with its input/output
// TensorInfos by hand, then drives infer() / create() / run() as the runtime
// would.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <deque>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "ops/op_def.h"
#include "thread_pool.h"

namespace synet::testing {

template <class T>
constexpr DType dtype_of() {
  if constexpr (std::is_same_v<T, float>) return DType::kFloat32;
  else if constexpr (std::is_same_v<T, int64_t>) return DType::kInt64;
  else if constexpr (std::is_same_v<T, int32_t>) return DType::kInt32;
  else if constexpr (std::is_same_v<T, int8_t>) return DType::kInt8;
  else return DType::kUint8;  // also used for bool bytes; see input_bool
}

class OpHarness {
 public:
  explicit OpHarness(OpType op, std::string name = "test_node") {
    node.op = op;
    node.name = std::move(name);
  }

  Node node;

  template <class T>
  OpHarness& input(const Shape& shape, const std::vector<T>& values, bool constant = false,
                   DType dtype = dtype_of<T>()) {
    TensorInfo t;
    t.name = "in" + std::to_string(inputs_.size());
    t.dtype = dtype;
    t.shape = shape;
    t.kind = constant ? TensorKind::kConstant : TensorKind::kInput;
    EXPECT_EQ(static_cast<size_t>(shape.numel()), values.size()) << "test bug: value count for " << t.name;
    auto& buf = storage_.emplace_back(values.size() * sizeof(T) + 8);
    if (!values.empty()) std::memcpy(buf.data(), values.data(), values.size() * sizeof(T));
    if (constant) t.data = reinterpret_cast<const std::byte*>(buf.data());
    inputs_.push_back(t);
    data_.push_back(buf.data());
    return *this;
  }
  template <class T>
  OpHarness& constant(const Shape& shape, const std::vector<T>& values) {
    return input<T>(shape, values, true);
  }
  OpHarness& input_bool(const Shape& shape, const std::vector<uint8_t>& values, bool constant = false) {
    return input<uint8_t>(shape, values, constant, DType::kBool);
  }
  OpHarness& absent() {
    inputs_.emplace_back();
    data_.push_back(nullptr);
    absent_.push_back(inputs_.size() - 1);
    return *this;
  }
  OpHarness& outputs(size_t n) {
    outputs_.assign(n, TensorInfo{});
    for (size_t i = 0; i < n; ++i) outputs_[i].name = "out" + std::to_string(i);
    return *this;
  }

  NodeView view() {
    if (outputs_.empty()) outputs(1);
    in_ptrs_.clear();
    out_ptrs_.clear();
    for (size_t i = 0; i < inputs_.size(); ++i) in_ptrs_.push_back(is_absent(i) ? nullptr : &inputs_[i]);
    for (auto& o : outputs_) out_ptrs_.push_back(&o);
    return NodeView{node, in_ptrs_, out_ptrs_};
  }

  const OpDef& def() const {
    const OpDef* d = find_op_def(node.op);
    EXPECT_NE(d, nullptr);
    return *d;
  }

  Status infer() {
    if (outputs_.empty()) outputs(1);
    for (auto& o : outputs_) {
      o.dtype = DType::kUndefined;
      o.shape = Shape{};
    }
    return def().infer(view());
  }

  // infer + create + run. `inplace` makes output 0 share input 0's buffer.
  Status run(ThreadPool* pool = nullptr, bool inplace = false) {
    SYNET_RETURN_IF_ERROR(infer());
    auto kernel = def().create(view(), KernelConfig{});
    if (!kernel.ok()) return kernel.status();
    kernel_ = std::move(kernel).value();
    std::vector<TensorRef> ins, outs;
    for (size_t i = 0; i < inputs_.size(); ++i) {
      TensorRef r;
      r.dtype = inputs_[i].dtype;
      r.shape = inputs_[i].shape;
      r.data = data_[i];
      ins.push_back(r);
    }
    out_bufs_.clear();
    for (size_t i = 0; i < outputs_.size(); ++i) {
      TensorRef r;
      r.dtype = outputs_[i].dtype;
      r.shape = outputs_[i].shape;
      // 0xCD fill catches elements a kernel forgets to write.
      out_bufs_.emplace_back(outputs_[i].nbytes() + 8, static_cast<unsigned char>(0xCD));
      r.data = out_bufs_.back().data();
      if (inplace && i == 0) {
        EXPECT_EQ(outputs_[0].nbytes(), inputs_[0].nbytes());
        r.data = data_[0];
      }
      outs.push_back(r);
    }
    inplace_ = inplace;
    std::vector<unsigned char> scratch(kernel_->scratch_bytes() + 64);
    KernelArgs args{ins, outs, scratch.data(), pool};
    return kernel_->run(args);
  }

  const TensorInfo& out_info(size_t i = 0) const { return outputs_[i]; }
  template <class T>
  std::vector<T> out(size_t i = 0) const {
    std::vector<T> v(static_cast<size_t>(outputs_[i].shape.numel()));
    const void* src = (inplace_ && i == 0) ? data_[0] : out_bufs_[i].data();
    if (!v.empty()) std::memcpy(v.data(), src, v.size() * sizeof(T));
    return v;
  }

 private:
  bool is_absent(size_t i) const {
    for (size_t a : absent_)
      if (a == i) return true;
    return false;
  }
  std::vector<TensorInfo> inputs_;
  std::vector<TensorInfo> outputs_;
  std::deque<std::vector<unsigned char>> storage_;
  std::vector<void*> data_;
  std::vector<size_t> absent_;
  std::vector<const TensorInfo*> in_ptrs_;
  std::vector<TensorInfo*> out_ptrs_;
  std::deque<std::vector<unsigned char>> out_bufs_;
  std::unique_ptr<Kernel> kernel_;
  bool inplace_ = false;
};

// Expect `st` to fail with `code` and a message containing every fragment.
inline void expect_error(const Status& st, StatusCode code, std::initializer_list<const char*> fragments) {
  EXPECT_FALSE(st.ok());
  EXPECT_EQ(st.code(), code) << st.to_string();
  for (const char* f : fragments) EXPECT_NE(st.message().find(f), std::string::npos) << "missing '" << f << "' in: " << st.message();
}

inline std::vector<int64_t> strides_of(const Shape& s) {
  std::vector<int64_t> st(static_cast<size_t>(s.rank));
  int64_t acc = 1;
  for (int d = s.rank - 1; d >= 0; --d) {
    st[static_cast<size_t>(d)] = acc;
    acc *= s[d];
  }
  return st;
}

// Multi-index of flat `i` in `s`.
inline std::vector<int64_t> unravel(int64_t i, const Shape& s) {
  std::vector<int64_t> idx(static_cast<size_t>(s.rank));
  for (int d = s.rank - 1; d >= 0; --d) {
    idx[static_cast<size_t>(d)] = i % s[d];
    i /= s[d];
  }
  return idx;
}

inline std::vector<float> random_floats(size_t n, std::mt19937& rng, float lo = -3.f, float hi = 3.f) {
  std::uniform_real_distribution<float> dist(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = dist(rng);
  return v;
}

inline std::vector<int64_t> iota64(int64_t n, int64_t start = 0) {
  std::vector<int64_t> v(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) v[static_cast<size_t>(i)] = start + i;
  return v;
}

}  // namespace synet::testing
