// Shared helpers for the deploy-format tests: a sample graph that uses every
// encodable feature, aligned parsing, and byte patching with a fixed checksum.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "deploy/crc32c.h"
#include "deploy/deploy_format.h"
#include "deploy/deploy_reader.h"
#include "deploy/deploy_writer.h"
#include "graph.h"

namespace synet::deploy_test {

inline Graph make_sample_graph() {
  Graph g;
  const int32_t image = g.add_tensor("image", DType::kFloat32, Shape{1, 3, 4, 4}, TensorKind::kInput);
  std::vector<float> w(2 * 3 * 3 * 3);
  for (size_t i = 0; i < w.size(); ++i) w[i] = 0.25f * static_cast<float>(i) - 3.f;
  const int32_t weight = g.add_constant("conv.weight", DType::kFloat32, Shape{2, 3, 3, 3}, w.data());
  const float bias_v[2] = {0.5f, -1.5f};
  const int32_t bias = g.add_constant("conv.bias", DType::kFloat32, Shape{2}, bias_v);
  const int64_t shape_v[2] = {1, -1};
  const int32_t shape = g.add_constant("reshape.shape", DType::kInt64, Shape{2}, shape_v);
  const uint8_t mask_v[3] = {1, 0, 1};
  g.add_constant("mask", DType::kBool, Shape{3}, mask_v);
  g.add_constant("empty", DType::kFloat32, Shape{0, 4}, nullptr);
  const int32_t scalar_v = -7;
  g.add_constant("scalar", DType::kInt32, Shape{}, &scalar_v);
  const int32_t conv_out = g.add_tensor("conv_out", DType::kFloat32, Shape{1, 2, 4, 4}, TensorKind::kIntermediate);
  const int32_t flat = g.add_tensor("flat", DType::kFloat32, Shape{1, 32}, TensorKind::kIntermediate);

  Node conv;
  conv.name = "Conv_0";
  conv.op = OpType::kConv;
  conv.inputs = {image, weight, bias, -1};
  conv.outputs = {conv_out};
  conv.set_attr_ints("kernel_shape", {3, 3});
  conv.set_attr_ints("pads", {1, 1, 1, 1});
  conv.set_attr_int("group", 1);
  conv.set_attr_string("activation", "relu");
  conv.set_attr_float("alpha", 0.125f);
  conv.set_attr_floats("scales", {1.f, -2.5f, 1e-30f});
  conv.set_attr_ints("no_ints", {});
  conv.set_attr_string("empty_str", "");
  g.nodes.push_back(conv);

  Node reshape;
  reshape.name = "Reshape_1";
  reshape.op = OpType::kReshape;
  reshape.inputs = {conv_out, shape};
  reshape.outputs = {flat};
  g.nodes.push_back(reshape);

  g.inputs = {image};
  g.outputs = {flat};
  g.metadata = {{"producer", "synet-test"}, {"classes", "ground,obstacle"}, {"empty", ""}};
  return g;
}

// A deploy file in 64-byte aligned memory, as an mmap would give it.
class AlignedFile {
 public:
  explicit AlignedFile(std::span<const std::byte> bytes) : buf_(std::make_unique<AlignedBuffer>(bytes.size())) {
    if (!bytes.empty()) std::memcpy(buf_->data(), bytes.data(), bytes.size());
  }
  std::span<const std::byte> bytes() const { return {buf_->data(), buf_->size()}; }

 private:
  std::unique_ptr<AlignedBuffer> buf_;
};

inline std::vector<std::byte> serialize_or_die(const Graph& g, bool validate = true) {
  WriteOptions opt;
  opt.validate = validate;
  auto r = serialize_deploy_file(g, opt);
  if (!r.ok()) return {};
  return std::move(r).value();
}

inline Status parse_status(std::span<const std::byte> bytes, bool verify_checksum = true) {
  AlignedFile f(bytes);
  ParseOptions opt;
  opt.verify_checksum = verify_checksum;
  return parse_deploy_file(f.bytes(), opt).status();
}

inline void fix_checksum(std::vector<std::byte>& b) {
  uint32_t crc = crc32c(b.data(), deploy::kOffChecksum);
  const size_t rest = deploy::kOffChecksum + deploy::kChecksumSize;
  crc = crc32c_extend(crc, b.data() + rest, b.size() - rest);
  deploy::store_le<uint32_t>(b.data() + deploy::kOffChecksum, crc);
}

template <class T>
void poke(std::vector<std::byte>& b, size_t at, T v) {
  deploy::store_le<T>(b.data() + at, v);
}
template <class T>
T peek(const std::vector<std::byte>& b, size_t at) {
  return deploy::load_le<T>(b.data() + at);
}

// Offset just past the length-prefixed string `s` in the file (the record's
// next field); SIZE_MAX if absent.
inline size_t after_string(const std::vector<std::byte>& b, const std::string& s) {
  std::vector<std::byte> needle(4 + s.size());
  deploy::store_le<uint32_t>(needle.data(), static_cast<uint32_t>(s.size()));
  std::memcpy(needle.data() + 4, s.data(), s.size());
  for (size_t i = 0; i + needle.size() <= b.size(); ++i)
    if (std::memcmp(b.data() + i, needle.data(), needle.size()) == 0) return i + needle.size();
  return SIZE_MAX;
}

inline size_t section_offset(const std::vector<std::byte>& b, deploy::Section s) {
  return static_cast<size_t>(peek<uint64_t>(b, deploy::section_entry_offset(s)));
}

}  // namespace synet::deploy_test
