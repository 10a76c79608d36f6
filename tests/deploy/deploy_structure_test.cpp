// Record-level and graph-level errors: forged counts, sizes and enums inside
// sections (patched with a valid checksum, so the structural check fires),
// and inconsistent graphs written with validation off.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "deploy_test_util.h"

namespace synet {
namespace {

using namespace deploy_test;  // NOLINT
namespace df = deploy;

#define EXPECT_ERROR_MENTIONS(status, text)                                        \
  do {                                                                             \
    const Status st_ = (status);                                                   \
    EXPECT_FALSE(st_.ok()) << "expected an error mentioning \"" << (text) << "\""; \
    EXPECT_NE(st_.message().find(text), std::string::npos) << st_.message();       \
  } while (0)

constexpr uint64_t kU64Max = std::numeric_limits<uint64_t>::max();

class DeployRecords : public ::testing::Test {
 protected:
  void SetUp() override {
    good_ = serialize_or_die(make_sample_graph());
    ASSERT_FALSE(good_.empty());
  }
  // Field offsets inside the record that starts with name `name`.
  size_t rec(const std::string& name) {
    const size_t at = after_string(good_, name);
    EXPECT_NE(at, SIZE_MAX) << name;
    return at;
  }
  template <class T>
  Status with(size_t at, T v) {
    std::vector<std::byte> b = good_;
    poke<T>(b, at, v);
    fix_checksum(b);
    return parse_status(b);
  }
  std::vector<std::byte> good_;
};

// Tensor record after its name: u8 dtype, u8 kind, u8 rank, u8 pad, i64 dims[rank], u64 offset, u64 size.
TEST_F(DeployRecords, TensorEnumsAndRank) {
  const size_t w = rec("conv.weight");
  for (uint8_t dt : {uint8_t{0}, kDTypeCount, uint8_t{255}})
    EXPECT_ERROR_MENTIONS(with<uint8_t>(w, dt), "tensor 1 'conv.weight': dtype " + std::to_string(dt));
  EXPECT_ERROR_MENTIONS(with<uint8_t>(w + 1, kTensorKindCount), "kind 3 is not a known tensor kind");
  EXPECT_ERROR_MENTIONS(with<uint8_t>(w + 2, 9), "rank 9 exceeds the maximum 8");
  EXPECT_ERROR_MENTIONS(with<uint8_t>(w + 2, 255), "rank 255");
  EXPECT_ERROR_MENTIONS(with<uint8_t>(w + 3, 1), "reserved byte");
}

TEST_F(DeployRecords, TensorDims) {
  const size_t w = rec("conv.weight");
  EXPECT_ERROR_MENTIONS(with<int64_t>(w + 4 + 8, -1), "dimension 1 is -1");
  EXPECT_ERROR_MENTIONS(with<int64_t>(w + 4, std::numeric_limits<int64_t>::min()), "dimension 0");
  // Element count * size overflows: caught before any size comparison.
  const size_t c = rec("conv_out");
  EXPECT_ERROR_MENTIONS(with<int64_t>(c + 4 + 8, int64_t{1} << 62), "is larger than");
  EXPECT_ERROR_MENTIONS(with<int64_t>(c + 4 + 16, std::numeric_limits<int64_t>::max()), "is larger than");
  // A constant whose dims grow no longer matches its data size.
  EXPECT_ERROR_MENTIONS(with<int64_t>(w + 4, 3), "needs exactly");
}

TEST_F(DeployRecords, ConstantDataRange) {
  const size_t w = rec("conv.weight");
  const size_t off = w + 4 + 4 * 8;
  const size_t size = off + 8;
  const uint64_t real = peek<uint64_t>(good_, off);
  EXPECT_ERROR_MENTIONS(with<uint64_t>(off, real + 1), "data offset " + std::to_string(real + 1) + " is not a multiple of 64");
  EXPECT_ERROR_MENTIONS(with<uint64_t>(off, kU64Max - 63), "is outside the data section");
  EXPECT_ERROR_MENTIONS(with<uint64_t>(off, 0), "tensor 1 'conv.weight': data [offset 0, 216 bytes) is outside");
  EXPECT_ERROR_MENTIONS(with<uint64_t>(off, good_.size() & ~uint64_t{63}), "is outside the data section");
  EXPECT_ERROR_MENTIONS(with<uint64_t>(size, 217), "data size is 217 bytes");
  EXPECT_ERROR_MENTIONS(with<uint64_t>(size, kU64Max), "data size is");
  // Data on a non-constant tensor.
  const size_t c = rec("conv_out") + 4 + 4 * 8;
  EXPECT_ERROR_MENTIONS(with<uint64_t>(c, real), "non-constant tensor has data");
  EXPECT_ERROR_MENTIONS(with<uint64_t>(c + 8, 4), "non-constant tensor has data");
}

TEST_F(DeployRecords, HugeCountsAndStringLengths) {
  const size_t tensors = section_offset(good_, df::Section::kTensors);
  const size_t nodes = section_offset(good_, df::Section::kNodes);
  const size_t io = section_offset(good_, df::Section::kGraphIO);
  const size_t meta = section_offset(good_, df::Section::kMetadata);
  for (uint32_t n : {0xFFFFFFFFu, 0x80000000u, 0x10000000u}) {
    EXPECT_ERROR_MENTIONS(with<uint32_t>(tensors, n), "tensor count is " + std::to_string(n));
    EXPECT_ERROR_MENTIONS(with<uint32_t>(nodes, n), "node count is " + std::to_string(n));
    EXPECT_ERROR_MENTIONS(with<uint32_t>(io, n), "graph input count is");
    EXPECT_ERROR_MENTIONS(with<uint32_t>(meta, n), "entry count is");
    EXPECT_ERROR_MENTIONS(with<uint32_t>(tensors + 4, n), "name: string length");  // first tensor's name
    EXPECT_ERROR_MENTIONS(with<uint32_t>(meta + 4, n), "key: string length");
  }
  // Node record after its name: u16 op, u16 pad, u32 #inputs, i32..., u32 #outputs, ...
  const size_t conv = rec("Conv_0");
  EXPECT_ERROR_MENTIONS(with<uint32_t>(conv + 4, 0xFFFFFFFFu), "node 0 'Conv_0' (file offset");
  EXPECT_ERROR_MENTIONS(with<uint32_t>(conv + 4, 0xFFFFFFFFu), "input count is 4294967295");
  const size_t outs = conv + 8 + 4 * 4;
  EXPECT_ERROR_MENTIONS(with<uint32_t>(outs, 0x40000000u), "output count is");
  EXPECT_ERROR_MENTIONS(with<uint32_t>(outs + 8, 0xFFFFFFFFu), "attribute count is");
  // Attribute record after its name: u8 type, u8 pad[3], value.
  const size_t ints = rec("kernel_shape");
  EXPECT_ERROR_MENTIONS(with<uint32_t>(ints + 4, 0xFFFFFFFFu), "ints attribute count is");
  const size_t floats = rec("scales");
  EXPECT_ERROR_MENTIONS(with<uint32_t>(floats + 4, 0x3FFFFFFFu), "floats attribute count is");
  const size_t str = rec("activation");
  EXPECT_ERROR_MENTIONS(with<uint32_t>(str + 4, 0xFFFFFFF0u), "string attribute: string length");
}

TEST_F(DeployRecords, NodeAndAttributeEnums) {
  const size_t conv = rec("Conv_0");
  for (uint16_t op : {uint16_t{0}, static_cast<uint16_t>(OpType::kCount), uint16_t{0xFFFF}})
    EXPECT_ERROR_MENTIONS(with<uint16_t>(conv, op), "node 0 'Conv_0': op type " + std::to_string(op) + " is not known");
  EXPECT_ERROR_MENTIONS(with<uint16_t>(conv + 2, 1), "reserved byte");
  const size_t group = rec("group");
  for (uint8_t t : {uint8_t{0}, uint8_t{6}, uint8_t{255}})
    EXPECT_ERROR_MENTIONS(with<uint8_t>(group, t), "attribute 'group' has type " + std::to_string(t));
  EXPECT_ERROR_MENTIONS(with<uint8_t>(group + 3, 1), "attribute padding");
}

TEST_F(DeployRecords, NodeIndices) {
  const size_t in0 = rec("Conv_0") + 8;
  EXPECT_ERROR_MENTIONS(with<int32_t>(in0, 9999), "node 0 'Conv_0' (Conv): input 0 refers to tensor 9999, but there are 9 tensors");
  EXPECT_ERROR_MENTIONS(with<int32_t>(in0, -5), "input 0 refers to tensor -5");
  EXPECT_ERROR_MENTIONS(with<int32_t>(in0, std::numeric_limits<int32_t>::min()), "input 0 refers to tensor -2147483648");
  const size_t out0 = in0 + 4 * 4 + 4;
  EXPECT_ERROR_MENTIONS(with<int32_t>(out0, -1), "-1 is allowed for optional inputs only");
  EXPECT_ERROR_MENTIONS(with<int32_t>(out0, 9), "output 0 refers to tensor 9");
  const size_t io = section_offset(good_, df::Section::kGraphIO);
  EXPECT_ERROR_MENTIONS(with<int32_t>(io + 4, 12), "graph input 0 refers to tensor 12, but there are 9 tensors");
  EXPECT_ERROR_MENTIONS(with<int32_t>(io + 12, -1), "graph output 0 refers to tensor -1");
}

// ---- graph-level consistency, via graphs written with validation off ----

Status parse_graph(const Graph& g) {
  const auto bytes = serialize_or_die(g, /*validate=*/false);
  EXPECT_FALSE(bytes.empty());
  const Status st = parse_status(bytes);
  // The in-memory check and the loader agree.
  EXPECT_EQ(st.message(), validate_graph_structure(g).message());
  return st;
}

TEST(DeployGraph, UseBeforeDefinition) {
  Graph g = make_sample_graph();
  std::swap(g.nodes[0], g.nodes[1]);
  EXPECT_ERROR_MENTIONS(parse_graph(g), "node 0 'Reshape_1' (Reshape): input 0 uses tensor 7 'conv_out' before any node produces it");
}

TEST(DeployGraph, Cycles) {
  Graph g = make_sample_graph();
  g.nodes[0].inputs[0] = g.find_tensor("flat");  // Conv reads Reshape's output, Reshape reads Conv's
  EXPECT_ERROR_MENTIONS(parse_graph(g), "before any node produces it");
  Graph self = make_sample_graph();
  self.nodes[1].inputs[0] = self.nodes[1].outputs[0];
  EXPECT_ERROR_MENTIONS(parse_graph(self), "input 0 uses tensor 8 'flat' before");
}

TEST(DeployGraph, ProducedTwiceOrNever) {
  Graph g = make_sample_graph();
  g.nodes[1].outputs[0] = g.nodes[0].outputs[0];
  EXPECT_ERROR_MENTIONS(parse_graph(g), "already produced by node 0 'Conv_0'");
  g = make_sample_graph();
  g.add_tensor("dangling", DType::kFloat32, Shape{1}, TensorKind::kIntermediate);
  EXPECT_ERROR_MENTIONS(parse_graph(g), "tensor 9 'dangling' is neither a constant nor a graph input");
  g = make_sample_graph();
  g.nodes[0].outputs[0] = g.find_tensor("conv.bias");
  EXPECT_ERROR_MENTIONS(parse_graph(g), "writes tensor 2 'conv.bias', which is a constant");
  g = make_sample_graph();
  g.nodes[0].outputs[0] = g.find_tensor("image");
  EXPECT_ERROR_MENTIONS(parse_graph(g), "which is a graph input");
  g = make_sample_graph();
  g.nodes[1].outputs.clear();
  EXPECT_ERROR_MENTIONS(parse_graph(g), "'Reshape_1' (Reshape): has no outputs");
}

TEST(DeployGraph, GraphInputsAndOutputs) {
  Graph g = make_sample_graph();
  g.inputs.push_back(g.find_tensor("conv.weight"));
  EXPECT_ERROR_MENTIONS(parse_graph(g), "graph input 1 refers to tensor 1 'conv.weight', which is a constant");
  g = make_sample_graph();
  g.inputs.push_back(g.inputs[0]);
  EXPECT_ERROR_MENTIONS(parse_graph(g), "more than once");
  g = make_sample_graph();
  g.inputs.clear();
  EXPECT_ERROR_MENTIONS(parse_graph(g), "tensor 0 'image' has kind input but is not in the graph's input list");
  g = make_sample_graph();
  g.outputs.clear();
  EXPECT_ERROR_MENTIONS(parse_graph(g), "graph has no outputs");
  g = make_sample_graph();
  g.outputs.push_back(g.outputs[0]);
  EXPECT_ERROR_MENTIONS(parse_graph(g), "graph output 1: tensor 8 'flat' is listed as a graph output more than once");
  g = make_sample_graph();
  g.outputs.push_back(42);
  EXPECT_ERROR_MENTIONS(parse_graph(g), "graph output 1 refers to tensor 42");
}

TEST(DeployGraph, NamesAndKeys) {
  Graph g = make_sample_graph();
  g.tensors[3].name = "conv.weight";
  EXPECT_ERROR_MENTIONS(parse_graph(g), "tensor 3 'conv.weight': name is already used by tensor 1");
  g = make_sample_graph();
  g.tensors[8].name.clear();
  EXPECT_ERROR_MENTIONS(parse_graph(g), "tensor 8 has an empty name");
  g = make_sample_graph();
  g.nodes[0].attrs.push_back(g.nodes[0].attrs[0]);
  EXPECT_ERROR_MENTIONS(parse_graph(g), "attribute 'kernel_shape' appears more than once");
  g = make_sample_graph();
  g.metadata.emplace_back("producer", "again");
  EXPECT_ERROR_MENTIONS(parse_graph(g), "metadata entry 3: key 'producer' appears more than once");
}

TEST(DeployGraph, InMemoryOnlyChecks) {
  Graph g = make_sample_graph();
  g.tensors[1].data = nullptr;
  EXPECT_ERROR_MENTIONS(validate_graph_structure(g), "tensor 1 'conv.weight': constant has no data");
  g = make_sample_graph();
  g.tensors[7].shape.rank = 9;
  EXPECT_ERROR_MENTIONS(validate_graph_structure(g), "rank 9");
  g = make_sample_graph();
  g.nodes[0].attrs[0].type = static_cast<AttrType>(9);
  EXPECT_ERROR_MENTIONS(validate_graph_structure(g), "attribute 'kernel_shape' has unknown type 9");
  EXPECT_TRUE(validate_graph_structure(make_sample_graph()).ok());
}

}  // namespace
}  // namespace synet
