#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "deploy/deploy_writer.h"
#include "graph_builder.h"
#include "platform/cpu_features.h"
#include "synet/synet.h"

namespace synet {
namespace {

using testing::GraphBuilder;

// y = sqrt(x) + c ; z = Conv(y) with a 3x3 kernel, relu-fused.
Graph small_graph() {
  GraphBuilder b;
  int32_t x = b.input("x", {1, 2, 5, 6});
  int32_t s = b.node(OpType::kSqrt, {x}, {1, 2, 5, 6});
  std::vector<float> cvals(2 * 5 * 6);
  for (size_t i = 0; i < cvals.size(); ++i) cvals[i] = 0.25f * static_cast<float>(i % 7) - 0.5f;
  int32_t c = b.constant("c", {1, 2, 5, 6}, cvals);
  int32_t y = b.node(OpType::kAdd, {s, c}, {1, 2, 5, 6});
  std::vector<float> w(3 * 2 * 3 * 3);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  for (float& v : w) v = d(rng);
  int32_t wt = b.constant("w", {3, 2, 3, 3}, w);
  int32_t bias = b.constant("bias", {3}, {0.1f, -0.2f, 0.3f});
  int32_t z = b.node(OpType::kConv, {y, wt, bias}, {1, 3, 5, 6});
  b.last_node().set_attr_ints("kernel_shape", {3, 3});
  b.last_node().set_attr_ints("pads", {1, 1, 1, 1});
  b.last_node().set_attr_string("activation", "relu");
  b.output(z);
  return b.take();
}

std::vector<float> input_values() {
  std::vector<float> v(60);
  for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(i) * 0.1f;
  return v;
}

// Straightforward evaluation of small_graph() for comparison.
std::vector<float> expected_output(const Graph& g) {
  const float* c = g.tensors[static_cast<size_t>(g.find_tensor("c"))].as<float>();
  const float* w = g.tensors[static_cast<size_t>(g.find_tensor("w"))].as<float>();
  const float* bias = g.tensors[static_cast<size_t>(g.find_tensor("bias"))].as<float>();
  std::vector<float> x = input_values(), y(60), z(90);
  for (size_t i = 0; i < 60; ++i) y[i] = std::sqrt(x[i]) + c[i];
  for (int oc = 0; oc < 3; ++oc)
    for (int oh = 0; oh < 5; ++oh)
      for (int ow = 0; ow < 6; ++ow) {
        double acc = bias[oc];
        for (int ic = 0; ic < 2; ++ic)
          for (int kh = 0; kh < 3; ++kh)
            for (int kw = 0; kw < 3; ++kw) {
              int ih = oh + kh - 1, iw = ow + kw - 1;
              if (ih < 0 || ih >= 5 || iw < 0 || iw >= 6) continue;
              acc += static_cast<double>(w[((oc * 2 + ic) * 3 + kh) * 3 + kw]) * y[static_cast<size_t>((ic * 5 + ih) * 6 + iw)];
            }
        z[static_cast<size_t>((oc * 5 + oh) * 6 + ow)] = static_cast<float>(std::max(0.0, acc));
      }
  return z;
}

TEST(Session, RunsAndMatchesHandComputation) {
  auto model = Model::from_graph(small_graph());
  ASSERT_TRUE(model.ok()) << model.status().to_string();
  auto session = Session::create(*model);
  ASSERT_TRUE(session.ok()) << session.status().to_string();
  auto in = (*session)->input("x");
  ASSERT_TRUE(in.ok());
  auto xv = input_values();
  std::memcpy(in->ptr, xv.data(), in->nbytes());
  ASSERT_TRUE((*session)->run().ok());
  auto out = (*session)->output("Conv_2_out");
  ASSERT_TRUE(out.ok()) << out.status().to_string();
  auto want = expected_output((*model)->graph());
  for (int i = 0; i < 90; ++i) EXPECT_NEAR(out->data<float>()[i], want[static_cast<size_t>(i)], 1e-5f) << i;
}

TEST(Session, UnknownNamesListTheRealOnes) {
  auto model = Model::from_graph(small_graph());
  ASSERT_TRUE(model.ok());
  auto session = Session::create(*model);
  ASSERT_TRUE(session.ok());
  auto in = (*session)->input("image");
  ASSERT_FALSE(in.ok());
  EXPECT_NE(in.status().message().find("'x'"), std::string::npos) << in.status().message();
}

TEST(Session, BoundBuffersAreUsedInPlace) {
  auto model = Model::from_graph(small_graph());
  ASSERT_TRUE(model.ok());
  auto session = Session::create(*model);
  ASSERT_TRUE(session.ok());
  auto xv = input_values();
  std::vector<float> out(90, -1.f);
  ASSERT_TRUE((*session)->bind_input("x", xv.data(), xv.size() * 4).ok());
  ASSERT_TRUE((*session)->bind_output("Conv_2_out", out.data(), out.size() * 4).ok());
  EXPECT_FALSE((*session)->bind_output("Conv_2_out", out.data(), 12).ok());
  ASSERT_TRUE((*session)->run().ok());
  auto want = expected_output((*model)->graph());
  for (int i = 0; i < 90; ++i) EXPECT_NEAR(out[static_cast<size_t>(i)], want[static_cast<size_t>(i)], 1e-5f);
}

// A session's arena includes its kernels' per-thread scratch, so the size
// asked beforehand must be for the same thread count and kernel set.
TEST(Session, PlannedArenaMatchesTheSessionsForItsThreadCount) {
  auto model = Model::from_graph(small_graph());
  ASSERT_TRUE(model.ok());
  for (int threads : {1, 3}) {
    SessionOptions opt;
    opt.num_threads = threads;
    auto plan = Session::plan_arena(**model, opt);
    ASSERT_TRUE(plan.ok());
    auto s = Session::create(*model, opt);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(plan->arena_bytes, (*s)->arena_plan().arena_bytes) << threads << " threads";
  }
  SessionOptions bad;
  bad.num_threads = 0;
  EXPECT_EQ(Session::plan_arena(**model, bad).status().code(), StatusCode::kInvalidArgument);
}

TEST(Session, CallerArenaIsCheckedAndUsed) {
  auto model = Model::from_graph(small_graph());
  ASSERT_TRUE(model.ok());
  auto plan = Session::plan_arena(**model);
  ASSERT_TRUE(plan.ok());
  ASSERT_GT(plan->arena_bytes, 0u);
  alignas(64) static std::byte arena[1 << 16];
  ASSERT_LE(plan->arena_bytes, sizeof arena);

  SessionOptions small;
  small.arena = std::span<std::byte>(arena, plan->arena_bytes - 64);
  auto s1 = Session::create(*model, small);
  ASSERT_FALSE(s1.ok());
  EXPECT_EQ(s1.status().code(), StatusCode::kArenaTooSmall);
  EXPECT_NE(s1.status().message().find(std::to_string(plan->arena_bytes)), std::string::npos);

  SessionOptions misaligned;
  misaligned.arena = std::span<std::byte>(arena + 8, plan->arena_bytes);
  EXPECT_FALSE(Session::create(*model, misaligned).ok());

  SessionOptions exact;
  exact.arena = std::span<std::byte>(arena, plan->arena_bytes);
  auto s2 = Session::create(*model, exact);
  ASSERT_TRUE(s2.ok()) << s2.status().to_string();
  auto in = (*s2)->input("x");
  ASSERT_TRUE(in.ok());
  EXPECT_GE(static_cast<std::byte*>(in->ptr), arena);
  EXPECT_LT(static_cast<std::byte*>(in->ptr), arena + plan->arena_bytes);
}

TEST(Session, OutputIsIdenticalForAnyThreadCount) {
  auto model = Model::from_graph(small_graph());
  ASSERT_TRUE(model.ok());
  std::vector<float> first;
  for (int threads : {1, 2, 3, 4}) {
    SessionOptions opt;
    opt.num_threads = threads;
    auto session = Session::create(*model, opt);
    ASSERT_TRUE(session.ok());
    auto xv = input_values();
    std::memcpy((*session)->input("x")->ptr, xv.data(), 240);
    ASSERT_TRUE((*session)->run().ok());
    auto out = (*session)->output("Conv_2_out");
    std::vector<float> got(out->data<float>(), out->data<float>() + 90);
    if (first.empty()) first = got;
    EXPECT_EQ(0, std::memcmp(first.data(), got.data(), 360)) << threads << " threads";
  }
}

TEST(Session, RejectsBadThreadCounts) {
  auto model = Model::from_graph(small_graph());
  ASSERT_TRUE(model.ok());
  SessionOptions opt;
  opt.num_threads = 0;
  EXPECT_FALSE(Session::create(*model, opt).ok());
}

TEST(Model, FromGraphRejectsInconsistentShapes) {
  Graph g = small_graph();
  // Record a wrong output shape for the conv: the op's own inference disagrees.
  g.tensors[static_cast<size_t>(g.outputs[0])].shape = Shape{1, 3, 5, 5};
  auto model = Model::from_graph(std::move(g));
  ASSERT_FALSE(model.ok());
  EXPECT_NE(model.status().message().find("Conv"), std::string::npos) << model.status().message();
}

TEST(Model, DeployFileRoundTripRunsTheSame) {
  Graph g = small_graph();
  auto want = expected_output(g);
  auto bytes = serialize_deploy_file(g);
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  // Model::from_buffer borrows the bytes and needs them 64-byte aligned.
  AlignedBuffer buf(bytes->size());
  std::memcpy(buf.data(), bytes->data(), bytes->size());
  auto model = Model::from_buffer(std::span<const std::byte>(buf.data(), bytes->size()));
  ASSERT_TRUE(model.ok()) << model.status().to_string();
  auto session = Session::create(*model);
  ASSERT_TRUE(session.ok());
  auto xv = input_values();
  std::memcpy((*session)->input("x")->ptr, xv.data(), 240);
  ASSERT_TRUE((*session)->run().ok());
  auto out = (*session)->output("Conv_2_out");
  for (int i = 0; i < 90; ++i) EXPECT_NEAR(out->data<float>()[i], want[static_cast<size_t>(i)], 1e-5f);

  // And through a file + mmap.
  const std::string path = ::testing::TempDir() + "/session_roundtrip.synet";
  ASSERT_TRUE(write_deploy_file(g, path).ok());
  auto loaded = Model::load(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status().to_string();
  EXPECT_EQ((*loaded)->weight_bytes(), (*model)->weight_bytes());
  EXPECT_FALSE(Model::load(path + ".missing").ok());
}

}  // namespace
}  // namespace synet

namespace synet {
namespace {

TEST(Session, KernelSetIsResolvedAndForcedSetsAreChecked) {
  auto model = Model::from_graph(small_graph());
  ASSERT_TRUE(model.ok());
  SessionOptions opt;
  opt.isa = "scalar";
  auto s = Session::create(*model, opt);
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_STREQ((*s)->isa(), "scalar");

  opt.isa = "sse9";
  auto bad = Session::create(*model, opt);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("sse9"), std::string::npos) << bad.status().message();

  // Whichever of these the CPU lacks must be refused, not run.
  for (const char* name : {"avx2", "avx512", "neon"}) {
    IsaLevel isa;
    ASSERT_TRUE(isa_from_name(name, &isa));
    opt.isa = name;
    auto r = Session::create(*model, opt);
    if (isa_supported(isa, cpu_features())) {
      ASSERT_TRUE(r.ok()) << r.status().to_string();
      EXPECT_STREQ((*r)->isa(), name);
    } else {
      ASSERT_FALSE(r.ok()) << name;
      EXPECT_EQ(r.status().code(), StatusCode::kUnsupportedHardware);
    }
  }
}

}  // namespace
}  // namespace synet
