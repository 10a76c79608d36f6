// Counts heap allocations during repeated Session::run() calls; any is a
// failure. operator new is always replaced; malloc/calloc/realloc too, except
// under AddressSanitizer, which owns those symbols.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <random>
#include <vector>

#include "graph.h"
#include "synet/synet.h"

#if defined(__SANITIZE_ADDRESS__)
#define SYNET_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SYNET_COUNT_MALLOC 0
#endif
#endif
#ifndef SYNET_COUNT_MALLOC
#define SYNET_COUNT_MALLOC 1
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocs{0};
inline void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if SYNET_COUNT_MALLOC
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* malloc(size_t n) {
  note();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  note();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  note();
  return __libc_realloc(p, n);
}
}
#endif

void* operator new(size_t n) {
  note();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return operator new(n); }
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  note();
  return std::malloc(n ? n : 1);
}
void* operator new[](size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void* operator new(size_t n, std::align_val_t a) {
  note();
  size_t al = static_cast<size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { std::free(p); }

namespace {

// A graph touching the main op families: conv (+fused residual/relu),
// elementwise, pooling, resize, reshape, concat, matmul, softmax, reduction.
synet::Graph hand_graph() {
  using namespace synet;
  Graph g;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> d(-0.5f, 0.5f);
  auto rnd = [&](size_t n) {
    std::vector<float> v(n);
    for (float& x : v) x = d(rng);
    return v;
  };
  auto node = [&](OpType op, std::vector<int32_t> in, Shape out_shape, DType dt = DType::kFloat32) {
    int32_t out = g.add_tensor("t" + std::to_string(g.tensors.size()), dt, out_shape, TensorKind::kIntermediate);
    Node n;
    n.name = std::string(op_type_name(op)) + std::to_string(g.nodes.size());
    n.op = op;
    n.inputs = std::move(in);
    n.outputs = {out};
    g.nodes.push_back(std::move(n));
    return out;
  };
  int32_t x = g.add_tensor("x", DType::kFloat32, {1, 4, 8, 10}, TensorKind::kInput);
  g.inputs.push_back(x);
  auto w1 = rnd(8 * 4 * 9);
  int32_t c1 = node(OpType::kConv, {x, g.add_constant("w1", DType::kFloat32, {8, 4, 3, 3}, w1.data())}, {1, 8, 8, 10});
  g.nodes.back().set_attr_ints("kernel_shape", {3, 3});
  g.nodes.back().set_attr_ints("pads", {1, 1, 1, 1});
  g.nodes.back().set_attr_string("activation", "relu");
  auto w2 = rnd(8 * 8);
  int32_t c2 = node(OpType::kConv, {c1, g.add_constant("w2", DType::kFloat32, {8, 8, 1, 1}, w2.data()), -1, c1},
                    {1, 8, 8, 10});
  g.nodes.back().set_attr_ints("kernel_shape", {1, 1});
  g.nodes.back().set_attr_string("activation", "relu");
  int32_t p = node(OpType::kAveragePool, {c2}, {1, 8, 4, 5});
  g.nodes.back().set_attr_ints("kernel_shape", {2, 2});
  g.nodes.back().set_attr_ints("strides", {2, 2});
  std::vector<float> scales = {1, 1, 2, 2};
  int32_t r = node(OpType::kResize, {p, -1, g.add_constant("scales", DType::kFloat32, {4}, scales.data())}, {1, 8, 8, 10});
  g.nodes.back().set_attr_string("mode", "linear");
  int32_t cat = node(OpType::kConcat, {c2, r}, {1, 16, 8, 10});
  g.nodes.back().set_attr_int("axis", 1);
  int64_t shp[] = {1, 16, 80};
  int32_t rs = node(OpType::kReshape, {cat, g.add_constant("shape", DType::kInt64, {3}, shp)}, {1, 16, 80});
  int32_t sg = node(OpType::kSigmoid, {rs}, {1, 16, 80});
  int32_t sm = node(OpType::kSoftmax, {sg}, {1, 16, 80});
  g.nodes.back().set_attr_int("axis", -1);
  auto wm = rnd(80 * 6);
  int32_t mm = node(OpType::kMatMul, {sm, g.add_constant("wm", DType::kFloat32, {80, 6}, wm.data())}, {1, 16, 6});
  int32_t red = node(OpType::kReduceMean, {mm}, {1, 1, 6});
  g.nodes.back().set_attr_ints("axes", {1});
  g.outputs.push_back(red);
  return g;
}

int check(const char* what, const std::shared_ptr<const synet::Model>& model) {
  for (int threads : {1, 2}) {
    synet::SessionOptions opt;
    opt.num_threads = threads;
    auto session = synet::Session::create(model, opt);
    if (!session.ok()) {
      std::fprintf(stderr, "%s: %s\n", what, session.status().to_string().c_str());
      return 1;
    }
    for (const auto& in : model->inputs()) {
      auto v = (*session)->input(in.name);
      if (v->dtype == synet::DType::kFloat32)
        for (int64_t i = 0; i < v->numel(); ++i) v->data<float>()[i] = static_cast<float>(i % 13) * 0.07f;
    }
    if (!(*session)->run().ok()) return 1;  // first run outside the count: nothing lazy should remain, but be fair
    g_allocs = 0;
    g_counting = true;
    bool ok = true;
    for (int i = 0; i < 5; ++i) ok = ok && (*session)->run().ok();
    g_counting = false;
    const long n = g_allocs.load();
    std::printf("%s, %d thread(s): %ld heap allocations in 5 runs (malloc %s)\n", what, threads, n,
                SYNET_COUNT_MALLOC ? "counted" : "not counted under ASan");
    if (!ok || n != 0) return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Sanity: the hook must see allocations, or a zero proves nothing.
  g_allocs = 0;
  g_counting = true;
  auto* probe = new std::vector<int>(100);
  g_counting = false;
  delete probe;
  if (g_allocs.load() < 1) {
    std::fprintf(stderr, "allocation hook is not active\n");
    return 1;
  }
  if (argc > 1) {
    auto model = synet::Model::load(argv[1]);
    if (!model.ok()) {
      std::fprintf(stderr, "%s\n", model.status().to_string().c_str());
      return 1;
    }
    return check(argv[1], *model);
  }
  auto model = synet::Model::from_graph(hand_graph());
  if (!model.ok()) {
    std::fprintf(stderr, "hand graph: %s\n", model.status().to_string().c_str());
    return 1;
  }
  return check("hand graph", *model);
}
