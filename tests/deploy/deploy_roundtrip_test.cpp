#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>
#include <vector>

#include "deploy_test_util.h"

namespace synet {
namespace {

using deploy_test::AlignedFile;
using deploy_test::make_sample_graph;

void expect_same_attrs(const Attribute& a, const Attribute& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.type, b.type) << a.name;
  EXPECT_EQ(a.i, b.i) << a.name;
  EXPECT_EQ(std::memcmp(&a.f, &b.f, sizeof(float)), 0) << a.name;  // bit-exact
  EXPECT_EQ(a.s, b.s) << a.name;
  EXPECT_EQ(a.ints, b.ints) << a.name;
  EXPECT_EQ(a.floats, b.floats) << a.name;
}

TEST(DeployRoundTrip, PreservesEverythingAndBorrowsAlignedData) {
  const Graph g = make_sample_graph();
  auto bytes = serialize_deploy_file(g);
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  AlignedFile file(*bytes);
  auto parsed = parse_deploy_file(file.bytes());
  ASSERT_TRUE(parsed.ok()) << parsed.status().to_string();
  const Graph& p = *parsed;

  ASSERT_EQ(p.tensors.size(), g.tensors.size());
  const std::byte* begin = file.bytes().data();
  const std::byte* end = begin + file.bytes().size();
  for (size_t i = 0; i < g.tensors.size(); ++i) {
    const TensorInfo& a = g.tensors[i];
    const TensorInfo& b = p.tensors[i];
    SCOPED_TRACE(a.name);
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.dtype, b.dtype);
    EXPECT_EQ(a.kind, b.kind);
    EXPECT_EQ(a.shape, b.shape);
    if (a.is_constant()) {
      ASSERT_NE(b.data, nullptr);
      EXPECT_GE(b.data, begin);
      EXPECT_LE(b.data + b.nbytes(), end);
      EXPECT_EQ(reinterpret_cast<uintptr_t>(b.data) % 64, 0u);
      if (a.nbytes() > 0) {
        EXPECT_EQ(std::memcmp(a.data, b.data, a.nbytes()), 0);
      }
    } else {
      EXPECT_EQ(b.data, nullptr);
    }
  }
  EXPECT_EQ(p.tensors[static_cast<size_t>(p.find_tensor("reshape.shape"))].as<int64_t>()[1], -1);
  EXPECT_EQ(p.tensors[static_cast<size_t>(p.find_tensor("scalar"))].as<int32_t>()[0], -7);
  EXPECT_EQ(p.tensors[static_cast<size_t>(p.find_tensor("empty"))].nbytes(), 0u);

  ASSERT_EQ(p.nodes.size(), g.nodes.size());
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    EXPECT_EQ(p.nodes[i].name, g.nodes[i].name);
    EXPECT_EQ(p.nodes[i].op, g.nodes[i].op);
    EXPECT_EQ(p.nodes[i].inputs, g.nodes[i].inputs);
    EXPECT_EQ(p.nodes[i].outputs, g.nodes[i].outputs);
    ASSERT_EQ(p.nodes[i].attrs.size(), g.nodes[i].attrs.size());
    for (size_t k = 0; k < g.nodes[i].attrs.size(); ++k) expect_same_attrs(p.nodes[i].attrs[k], g.nodes[i].attrs[k]);
  }
  EXPECT_EQ(p.nodes[0].inputs[3], -1);
  EXPECT_EQ(p.inputs, g.inputs);
  EXPECT_EQ(p.outputs, g.outputs);
  EXPECT_EQ(p.metadata, g.metadata);
  EXPECT_EQ(p.metadata_value("classes"), "ground,obstacle");
  EXPECT_TRUE(p.storage.empty());  // nothing copied

  // Every data offset is 64-aligned relative to the file start, too.
  auto again = serialize_deploy_file(p);
  ASSERT_TRUE(again.ok()) << again.status().to_string();
  EXPECT_EQ(*again, *bytes) << "serialization must be deterministic and lossless";
}

TEST(DeployRoundTrip, HeaderFields) {
  auto bytes = deploy_test::serialize_or_die(make_sample_graph());
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(std::memcmp(bytes.data(), "SYNET-RT", 8), 0);
  EXPECT_EQ(deploy_test::peek<uint16_t>(bytes, deploy::kOffMajor), deploy::kMajorVersion);
  EXPECT_EQ(deploy_test::peek<uint64_t>(bytes, deploy::kOffFileSize), bytes.size());
  EXPECT_EQ(deploy_test::section_offset(bytes, deploy::Section::kData) % 64, 0u);
  // Little-endian on disk regardless of host: the low byte comes first.
  EXPECT_EQ(static_cast<uint8_t>(bytes[deploy::kOffHeaderSize]), deploy::kHeaderSize & 0xFF);
}

TEST(DeployRoundTrip, MinimalGraphWithoutNodes) {
  Graph g;
  const int32_t x = g.add_tensor("x", DType::kUint8, Shape{5}, TensorKind::kInput);
  g.inputs = {x};
  g.outputs = {x};
  auto bytes = deploy_test::serialize_or_die(g);
  ASSERT_FALSE(bytes.empty());
  AlignedFile file(bytes);
  auto parsed = parse_deploy_file(file.bytes());
  ASSERT_TRUE(parsed.ok()) << parsed.status().to_string();
  EXPECT_EQ(parsed->tensors.size(), 1u);
  EXPECT_TRUE(parsed->nodes.empty());
}

TEST(DeployRoundTrip, WriterRejectsGraphTheLoaderWouldReject) {
  Graph g = make_sample_graph();
  g.nodes[1].inputs[0] = 77;
  auto r = serialize_deploy_file(g);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("refers to tensor 77"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("cannot write deploy file"), std::string::npos);
}

TEST(DeployRoundTrip, WriteFileMatchesSerialize) {
  const Graph g = make_sample_graph();
  const std::string path = ::testing::TempDir() + "deploy_roundtrip_" + std::to_string(::getpid()) + ".synet";
  ASSERT_TRUE(write_deploy_file(g, path).ok());
  std::ifstream in(path, std::ios::binary);
  std::vector<char> disk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto mem = deploy_test::serialize_or_die(g);
  ASSERT_EQ(disk.size(), mem.size());
  EXPECT_EQ(std::memcmp(disk.data(), mem.data(), mem.size()), 0);
  std::remove(path.c_str());

  const Status bad = write_deploy_file(g, "/nonexistent-dir/x.synet");
  EXPECT_EQ(bad.code(), StatusCode::kIoError);
  EXPECT_NE(bad.message().find("/nonexistent-dir/x.synet"), std::string::npos);
}

TEST(DeployRoundTrip, UnalignedBufferIsRejectedUnlessAllowed) {
  auto bytes = deploy_test::serialize_or_die(make_sample_graph());
  // Aligned storage viewed one byte in: every constant would be misaligned.
  std::vector<std::byte> shifted(bytes.size() + 1);
  std::memcpy(shifted.data() + 1, bytes.data(), bytes.size());
  AlignedFile base(shifted);
  const std::span<const std::byte> view = base.bytes().subspan(1);
  auto r = parse_deploy_file(view);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("aligned"), std::string::npos);
  ParseOptions opt;
  opt.require_aligned_buffer = false;
  EXPECT_TRUE(parse_deploy_file(view, opt).ok());
}

}  // namespace
}  // namespace synet
