#include "memory_planner.h"

#include <gtest/gtest.h>

#include <random>

#include "graph_builder.h"

namespace synet {
namespace {

using testing::GraphBuilder;

// Independent check of a plan: any two tensors in different buffers whose
// lifetimes overlap must occupy disjoint arena bytes, and every buffer fits.
void expect_valid(const Graph& g, const MemoryPlan& plan) {
  const size_t nt = g.tensors.size();
  const int end = static_cast<int>(g.nodes.size());
  std::vector<int> def(nt, -1), last(nt, -1);
  for (int32_t t : g.inputs) def[static_cast<size_t>(t)] = 0;
  for (int n = 0; n < end; ++n) {
    for (int32_t t : g.nodes[static_cast<size_t>(n)].outputs) def[static_cast<size_t>(t)] = n;
    for (int32_t t : g.nodes[static_cast<size_t>(n)].inputs)
      if (t >= 0) last[static_cast<size_t>(t)] = n;
  }
  for (int32_t t : g.outputs) last[static_cast<size_t>(t)] = end;
  for (size_t a = 0; a < nt; ++a) {
    if (g.tensors[a].is_constant()) continue;
    const int32_t ba = plan.tensor_buffer[a];
    ASSERT_GE(ba, 0);
    const size_t oa = plan.buffer_offset[static_cast<size_t>(ba)];
    ASSERT_LE(oa + g.tensors[a].nbytes(), plan.arena_bytes);
    EXPECT_EQ(oa % kArenaAlignment, 0u);
    for (size_t b = a + 1; b < nt; ++b) {
      if (g.tensors[b].is_constant()) continue;
      const int32_t bb = plan.tensor_buffer[b];
      if (ba == bb) continue;
      const bool live_together = def[a] <= std::max(last[b], def[b]) && def[b] <= std::max(last[a], def[a]);
      if (!live_together) continue;
      const size_t ob = plan.buffer_offset[static_cast<size_t>(bb)];
      const bool disjoint = oa + g.tensors[a].nbytes() <= ob || ob + g.tensors[b].nbytes() <= oa;
      EXPECT_TRUE(disjoint) << g.tensors[a].name << " and " << g.tensors[b].name << " overlap";
    }
  }
  EXPECT_GE(plan.arena_bytes, plan.lower_bound_bytes);
}

TEST(MemoryPlanner, ChainReusesMemory) {
  GraphBuilder b;
  int32_t x = b.input("x", {1, 1000});
  int32_t t = x;
  for (int i = 0; i < 6; ++i) t = b.node(OpType::kSqrt, {t}, {1, 1000});
  b.output(t);
  Graph g = b.take();
  MemoryPlan plan = plan_memory(g, std::vector<size_t>(g.nodes.size(), 0));
  expect_valid(g, plan);
  // Input, output and at most one or two ping-pong buffers: far below 7 tensors.
  EXPECT_LE(plan.arena_bytes, 4u * 4032u);
}

TEST(MemoryPlanner, ViewsAliasTheirInput) {
  GraphBuilder b;
  int32_t x = b.input("x", {2, 8});
  int32_t a = b.node(OpType::kSqrt, {x}, {2, 8});
  int32_t shape = b.constant_i64("shape", {1}, {16});
  int32_t r = b.node(OpType::kReshape, {a, shape}, {16});
  int32_t y = b.node(OpType::kSqrt, {r}, {16});
  b.output(y);
  Graph g = b.take();
  MemoryPlan plan = plan_memory(g, std::vector<size_t>(g.nodes.size(), 0));
  expect_valid(g, plan);
  EXPECT_EQ(plan.tensor_buffer[static_cast<size_t>(a)], plan.tensor_buffer[static_cast<size_t>(r)]);
  EXPECT_NE(plan.tensor_buffer[static_cast<size_t>(x)], plan.tensor_buffer[static_cast<size_t>(a)]);
}

TEST(MemoryPlanner, GraphOutputsAreNeverOverwritten) {
  GraphBuilder b;
  int32_t x = b.input("x", {64});
  int32_t a = b.node(OpType::kSqrt, {x}, {64});
  b.output(a);  // a is an output and also consumed below
  int32_t c = b.node(OpType::kSqrt, {a}, {64});
  b.output(c);
  Graph g = b.take();
  MemoryPlan plan = plan_memory(g, std::vector<size_t>(g.nodes.size(), 0));
  expect_valid(g, plan);
  EXPECT_NE(plan.tensor_buffer[static_cast<size_t>(a)], plan.tensor_buffer[static_cast<size_t>(c)]);
}

TEST(MemoryPlanner, ScratchIsPlannedPerNode) {
  GraphBuilder b;
  int32_t x = b.input("x", {64});
  int32_t a = b.node(OpType::kSqrt, {x}, {64});
  int32_t c = b.node(OpType::kSqrt, {a}, {64});
  b.output(c);
  Graph g = b.take();
  MemoryPlan plan = plan_memory(g, {1000, 3000});
  expect_valid(g, plan);
  ASSERT_GE(plan.node_scratch_buffer[0], 0);
  ASSERT_GE(plan.node_scratch_buffer[1], 0);
  EXPECT_EQ(plan.max_scratch_bytes, 3008u);
  EXPECT_GE(plan.arena_bytes, 3008u + 256u);
}

// Random DAGs of binary and unary ops over varied sizes.
TEST(MemoryPlanner, RandomGraphsAreValidAndNearTheBound) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    GraphBuilder b;
    std::vector<int32_t> live;
    std::vector<int64_t> sizes;
    const int64_t base = 1 + static_cast<int64_t>(rng() % 500);
    live.push_back(b.input("x", {base}));
    sizes.push_back(base);
    const int steps = 2 + static_cast<int>(rng() % 30);
    for (int s = 0; s < steps; ++s) {
      size_t pick = rng() % live.size();
      int32_t in = live[pick];
      const int64_t n = sizes[pick];
      int32_t out;
      if (rng() % 3 == 0) {
        // Concat with itself doubles the size.
        out = b.node(OpType::kConcat, {in, in}, {2 * n});
        b.last_node().set_attr_int("axis", 0);
        sizes.push_back(2 * n);
      } else if (rng() % 2 == 0 && live.size() > 1) {
        size_t other = rng() % live.size();
        if (sizes[other] != n) other = pick;
        out = b.node(OpType::kAdd, {in, live[other]}, {n});
        sizes.push_back(n);
      } else {
        out = b.node(OpType::kSqrt, {in}, {n});
        sizes.push_back(n);
      }
      live.push_back(out);
    }
    b.output(live.back());
    if (rng() % 2) b.output(live[live.size() / 2]);
    Graph g = b.take();
    MemoryPlan plan = plan_memory(g, std::vector<size_t>(g.nodes.size(), 0));
    expect_valid(g, plan);
    // Greedy-by-size is not optimal, but on chains like ours it stays close.
    EXPECT_LE(static_cast<double>(plan.arena_bytes), 2.0 * static_cast<double>(plan.lower_bound_bytes) + 64);
  }
}

}  // namespace
}  // namespace synet

namespace synet {
namespace {

TEST(MemoryPlanner, GraphInputsSurviveTheWholeRun) {
  testing::GraphBuilder b;
  int32_t x = b.input("x", {256});
  int32_t t = b.node(OpType::kSqrt, {x}, {256});  // the only reader of x
  for (int i = 0; i < 4; ++i) t = b.node(OpType::kSqrt, {t}, {256});
  b.output(t);
  Graph g = b.take();
  MemoryPlan plan = plan_memory(g, std::vector<size_t>(g.nodes.size(), 0));
  const size_t xo = plan.buffer_offset[static_cast<size_t>(plan.tensor_buffer[static_cast<size_t>(x)])];
  for (size_t i = 0; i < g.tensors.size(); ++i) {
    if (static_cast<int32_t>(i) == x) continue;
    const size_t o = plan.buffer_offset[static_cast<size_t>(plan.tensor_buffer[i])];
    EXPECT_TRUE(o + 1024 <= xo || xo + 1024 <= o) << g.tensors[i].name << " reuses the input's memory";
  }
}

}  // namespace
}  // namespace synet
