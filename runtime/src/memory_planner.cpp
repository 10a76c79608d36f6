#include "memory_planner.h"

#include <algorithm>
#include <numeric>

#include "ops/op_def.h"

namespace synet {

namespace {

size_t align_up(size_t v) { return (v + kArenaAlignment - 1) / kArenaAlignment * kArenaAlignment; }

struct Interval {
  int first = 0;
  int last = 0;
};

bool overlaps(const Interval& a, const Interval& b) { return a.first <= b.last && b.first <= a.last; }

}  // namespace

MemoryPlan plan_memory(const Graph& graph, const std::vector<size_t>& scratch_bytes) {
  const size_t nt = graph.tensors.size();
  const int steps = static_cast<int>(graph.nodes.size());
  MemoryPlan plan;
  plan.tensor_buffer.assign(nt, -1);

  std::vector<bool> is_graph_input(nt, false), is_graph_output(nt, false);
  for (int32_t t : graph.inputs) is_graph_input[static_cast<size_t>(t)] = true;
  for (int32_t t : graph.outputs) is_graph_output[static_cast<size_t>(t)] = true;

  // Last step that reads each tensor (graph outputs: past the end).
  std::vector<int> last_read(nt, -1);
  for (int n = 0; n < steps; ++n)
    for (int32_t t : graph.nodes[static_cast<size_t>(n)].inputs)
      if (t >= 0) last_read[static_cast<size_t>(t)] = n;
  for (int32_t t : graph.outputs) last_read[static_cast<size_t>(t)] = steps;

  std::vector<Interval> life;        // per buffer
  std::vector<size_t> bytes;         // per buffer
  std::vector<bool> buffer_pinned;   // holds a graph input or output
  auto new_buffer = [&](size_t t, int first) {
    plan.tensor_buffer[t] = static_cast<int32_t>(life.size());
    life.push_back({first, std::max(first, last_read[t])});
    bytes.push_back(align_up(graph.tensors[t].nbytes()));
    buffer_pinned.push_back(is_graph_input[t] || is_graph_output[t]);
  };
  // Graph inputs stay intact for the whole run: a caller may fill them once
  // and run again, so their memory is never reused within a run.
  for (int32_t t : graph.inputs) last_read[static_cast<size_t>(t)] = steps;
  for (int32_t t : graph.inputs) new_buffer(static_cast<size_t>(t), 0);

  plan.node_scratch_buffer.assign(static_cast<size_t>(steps), -1);
  for (int n = 0; n < steps; ++n) {
    const Node& node = graph.nodes[static_cast<size_t>(n)];
    const OpDef* def = find_op_def(node.op);
    for (size_t o = 0; o < node.outputs.size(); ++o) {
      const auto out = static_cast<size_t>(node.outputs[o]);
      if (plan.tensor_buffer[out] >= 0) continue;
      int32_t in0 = node.inputs.empty() ? -1 : node.inputs[0];
      int32_t share = -1;
      if (o == 0 && def != nullptr && in0 >= 0 && plan.tensor_buffer[static_cast<size_t>(in0)] >= 0 &&
          !is_graph_output[out]) {
        const int32_t b = plan.tensor_buffer[static_cast<size_t>(in0)];
        const bool same_bytes = graph.tensors[static_cast<size_t>(in0)].nbytes() == graph.tensors[out].nbytes();
        if (def->is_view && same_bytes) {
          share = b;  // a read-only reinterpretation: extend the buffer's life
        } else if (def->inplace_ok && same_bytes && !buffer_pinned[static_cast<size_t>(b)] &&
                   life[static_cast<size_t>(b)].last == n) {
          // The input dies here, so the op may overwrite it element by element.
          // Another input of this node in the same buffer is fine only if it is
          // read at the same indices (same shape), not broadcast.
          share = b;
          for (size_t k = 1; k < node.inputs.size(); ++k) {
            const int32_t other = node.inputs[k];
            if (other >= 0 && plan.tensor_buffer[static_cast<size_t>(other)] == b &&
                graph.tensors[static_cast<size_t>(other)].shape != graph.tensors[out].shape)
              share = -1;
          }
        }
      }
      if (share >= 0) {
        plan.tensor_buffer[out] = share;
        auto& lf = life[static_cast<size_t>(share)];
        lf.last = std::max(lf.last, last_read[out]);
        if (is_graph_output[out]) buffer_pinned[static_cast<size_t>(share)] = true;
      } else {
        new_buffer(out, n);
      }
    }
    if (n < static_cast<int>(scratch_bytes.size()) && scratch_bytes[static_cast<size_t>(n)] > 0) {
      plan.node_scratch_buffer[static_cast<size_t>(n)] = static_cast<int32_t>(life.size());
      life.push_back({n, n});
      bytes.push_back(align_up(scratch_bytes[static_cast<size_t>(n)]));
      buffer_pinned.push_back(false);
      plan.max_scratch_bytes = std::max(plan.max_scratch_bytes, bytes.back());
    }
  }

  // Lower bound: the most bytes simultaneously alive at any step.
  std::vector<size_t> live(static_cast<size_t>(steps) + 1, 0);
  for (size_t b = 0; b < life.size(); ++b)
    for (int s = life[b].first; s <= std::min(life[b].last, steps); ++s) live[static_cast<size_t>(s)] += bytes[b];
  plan.lower_bound_bytes = live.empty() ? 0 : *std::max_element(live.begin(), live.end());

  // Greedy by size: biggest first, lowest fitting offset.
  std::vector<size_t> order(life.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return bytes[a] > bytes[b]; });
  plan.buffer_offset.assign(life.size(), 0);
  plan.buffer_bytes = bytes;
  std::vector<size_t> placed;
  std::vector<std::pair<size_t, size_t>> busy;  // [offset, end) of overlapping placed buffers
  for (size_t b : order) {
    busy.clear();
    for (size_t p : placed)
      if (overlaps(life[b], life[p])) busy.emplace_back(plan.buffer_offset[p], plan.buffer_offset[p] + bytes[p]);
    std::sort(busy.begin(), busy.end());
    size_t offset = 0;
    for (const auto& [lo, hi] : busy) {
      if (offset + bytes[b] <= lo) break;
      offset = std::max(offset, hi);
    }
    plan.buffer_offset[b] = offset;
    plan.arena_bytes = std::max(plan.arena_bytes, offset + bytes[b]);
    placed.push_back(b);
  }
  return plan;
}

}  // namespace synet
