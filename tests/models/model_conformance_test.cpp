// End-to-end conformance: ONNX export -> import -> Session::run() vs PyTorch.
//
// Acceptance models are looked up in $SYNET_ACCEPTANCE_DIR (default: the build
// tree's acceptance/ dir, filled by `ninja acceptance_models`); missing files
// skip with instructions. The bundled tiny model is committed and always runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "graph.h"
#include "npy.h"
#include "platform/cpu_features.h"
#include "onnx_import.h"
#include "synet/synet.h"

namespace synet {
namespace {

namespace fs = std::filesystem;

constexpr double kMinCosine = 0.99999;
constexpr double kMaxAbsPerRange = 1e-4;

std::vector<std::string> split_csv(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

struct Comparison {
  double cosine = 0, max_abs = 0, range = 0;
};

Comparison compare(const float* got, const float* want, size_t n) {
  Comparison c;
  double dot = 0, ng = 0, nw = 0;
  float lo = want[0], hi = want[0];
  for (size_t i = 0; i < n; ++i) {
    dot += double(got[i]) * want[i];
    ng += double(got[i]) * got[i];
    nw += double(want[i]) * want[i];
    // NaN in `got` must fail, so it is counted as an infinite error.
    const double e = std::fabs(double(got[i]) - want[i]);
    c.max_abs = std::isnan(e) ? INFINITY : std::max(c.max_abs, e);
    lo = std::min(lo, want[i]);
    hi = std::max(hi, want[i]);
  }
  c.cosine = (ng > 0 && nw > 0) ? dot / std::sqrt(ng * nw) : (ng == nw ? 1.0 : 0.0);
  c.range = double(hi) - lo;
  return c;
}

// Runs `model` with one kernel set (`isa`, "" = the best for this CPU) and
// checks the result against PyTorch's output.
void check_kernel_set(const std::string& model_label, const std::shared_ptr<const Model>& model,
                      const std::string& isa, const std::string& input_npy, const std::string& output_npy,
                      std::chrono::steady_clock::time_point t0) {
  using clock = std::chrono::steady_clock;
  SessionOptions opt;
  opt.num_threads = 2;
  opt.isa = isa;
  auto session = Session::create(model, opt);
  ASSERT_TRUE(session.ok()) << session.status().to_string();
  const auto t1 = clock::now();
  const std::string label = model_label + " [" + (*session)->isa() + "]";

  auto input = read_npy(input_npy);
  ASSERT_TRUE(input.ok()) << input.status().to_string();
  auto expected = read_npy(output_npy);
  ASSERT_TRUE(expected.ok()) << expected.status().to_string();
  ASSERT_EQ(model->inputs().size(), 1u);
  ASSERT_EQ(model->outputs().size(), 1u);
  const TensorDesc& in_desc = model->inputs()[0];
  const TensorDesc& out_desc = model->outputs()[0];

  auto in_view = (*session)->input(in_desc.name);
  ASSERT_TRUE(in_view.ok()) << in_view.status().to_string();
  ASSERT_EQ(in_view->dtype, input->dtype);
  ASSERT_EQ(in_view->shape, input->shape) << in_view->shape.to_string() << " vs " << input->shape.to_string();
  ASSERT_EQ(in_view->nbytes(), input->data.size());
  std::memcpy(in_view->ptr, input->data.data(), input->data.size());

  Status st = (*session)->run();
  ASSERT_TRUE(st.ok()) << st.to_string();
  const auto t2 = clock::now();

  auto out_view = (*session)->output(out_desc.name);
  ASSERT_TRUE(out_view.ok()) << out_view.status().to_string();
  ASSERT_EQ(out_view->dtype, DType::kFloat32);
  ASSERT_EQ(expected->dtype, DType::kFloat32);
  ASSERT_EQ(out_view->shape, expected->shape)
      << out_view->shape.to_string() << " vs " << expected->shape.to_string();
  const size_t n = static_cast<size_t>(expected->shape.numel());
  ASSERT_GT(n, 0u);
  const Comparison c = compare(out_view->data<float>(), reinterpret_cast<const float*>(expected->data.data()), n);

  const auto ms = [](auto d) { return std::chrono::duration<double, std::milli>(d).count(); };
  std::printf("[ %s ] cosine %.9f  max_abs %.3g  range %.4g  (max_abs/range %.3g)  load %.0f ms  run %.0f ms\n",
              label.c_str(), c.cosine, c.max_abs, c.range, c.range > 0 ? c.max_abs / c.range : 0.0, ms(t1 - t0),
              ms(t2 - t1));
  EXPECT_GE(c.cosine, kMinCosine);
  EXPECT_LE(c.max_abs, kMaxAbsPerRange * c.range);

  // The planner's arena against the lower bound (most bytes live at once).
  const ArenaPlan& plan = (*session)->arena_plan();
  const double ratio = static_cast<double>(plan.arena_bytes) / static_cast<double>(plan.lower_bound_bytes);
  std::printf("[ %s ] arena %zu bytes, lower bound %zu bytes, ratio %.3f\n", label.c_str(), plan.arena_bytes,
              plan.lower_bound_bytes, ratio);
  // The core-runtime issue's bar is for lort_r50_psp; the others are printed
  // (vit_b16 plans at 1.100x its bound: greedy-by-size leaves one 197x768
  // block of fragmentation there).
  if (model_label.rfind("lort_r50_psp", 0) == 0) {
    EXPECT_LE(ratio, 1.10);
  }
}

// Imports `onnx_path`, runs it on input_npy and checks the result against output_npy.
void run_and_compare(const std::string& label, const std::string& onnx_path, const std::string& input_npy,
                     const std::string& output_npy) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto graph = import_onnx_file(onnx_path, ImportOptions{});
  ASSERT_TRUE(graph.ok()) << graph.status().to_string();
  auto model = Model::from_graph(std::move(*graph));
  ASSERT_TRUE(model.ok()) << model.status().to_string();
  // The reference kernels first (the conformance bar), then the fast kernels
  // this CPU picks by default, which may differ by rounding only.
  check_kernel_set(label, *model, "scalar", input_npy, output_npy, t0);
  if (std::string(isa_name(best_isa(cpu_features()))) != "scalar")
    check_kernel_set(label, *model, "", input_npy, output_npy, clock::now());
}

TEST(BundledModel, LortTinyMatchesPyTorch) {
  const std::string dir = SYNET_BUNDLED_DIR;
  for (const char* f : {"lort_tiny.onnx", "lort_tiny_input.npy", "lort_tiny_output.npy"})
    ASSERT_TRUE(fs::exists(fs::path(dir) / f))
        << dir << "/" << f << " is missing; it is committed (regenerate with models/export/make_bundled.py)";
  run_and_compare("lort_tiny", dir + "/lort_tiny.onnx", dir + "/lort_tiny_input.npy",
                  dir + "/lort_tiny_output.npy");
}

struct AcceptanceCase {
  std::string model;
  std::string opset;
};

// Keeps gtest (and ctest's listing) from printing the struct's raw bytes.
void PrintTo(const AcceptanceCase& c, std::ostream* os) { *os << c.model << " opset " << c.opset; }

std::vector<AcceptanceCase> acceptance_cases() {
  std::vector<AcceptanceCase> out;
  for (const std::string& m : split_csv(SYNET_ACCEPTANCE_MODEL_LIST))
    for (const std::string& o : split_csv(SYNET_ACCEPTANCE_OPSET_LIST)) out.push_back({m, o});
  return out;
}

class AcceptanceModel : public ::testing::TestWithParam<AcceptanceCase> {};

TEST_P(AcceptanceModel, MatchesPyTorch) {
  const char* env = std::getenv("SYNET_ACCEPTANCE_DIR");
  const fs::path dir = (env && *env) ? env : SYNET_ACCEPTANCE_DIR_DEFAULT;
  const AcceptanceCase& c = GetParam();
  const fs::path onnx = dir / (c.model + "_opset" + c.opset + ".onnx");
  const fs::path in = dir / (c.model + "_input.npy");
  const fs::path out = dir / (c.model + "_output.npy");
  // CI sets SYNET_REQUIRE_ACCEPTANCE=1 so that a missing export fails
  // instead of skipping.
  const char* require = std::getenv("SYNET_REQUIRE_ACCEPTANCE");
  const bool required = require != nullptr && std::string(require) == "1";
  for (const fs::path& p : {onnx, in, out})
    if (!fs::exists(p) && required)
      FAIL() << p.string() << " not found and SYNET_REQUIRE_ACCEPTANCE=1";
  for (const fs::path& p : {onnx, in, out})
    if (!fs::exists(p))
      GTEST_SKIP() << p.string() << " not found; make the acceptance models with `ninja -C <build dir> "
                   << "acceptance_models` (needs /usr/bin/python3 with torch, torchvision, onnx), or point "
                   << "SYNET_ACCEPTANCE_DIR at a directory that has them";
  run_and_compare(c.model + " opset " + c.opset, onnx.string(), in.string(), out.string());
}

INSTANTIATE_TEST_SUITE_P(Acceptance, AcceptanceModel, ::testing::ValuesIn(acceptance_cases()),
                         [](const ::testing::TestParamInfo<AcceptanceCase>& p) {
                           return p.param.model + "_opset" + p.param.opset;
                         });

}  // namespace
}  // namespace synet
