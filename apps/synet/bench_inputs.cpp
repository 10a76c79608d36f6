#include "bench_inputs.h"

#include <cstring>
#include <random>

#include "npy.h"
#include "npy_inputs.h"

namespace synet::cli {

bool fill_inputs(Session& session, const Model& model, const std::vector<std::string>& specs, std::string* error) {
  const auto& inputs = model.inputs();
  std::vector<bool> fed;
  if (!load_npy_inputs(session, model, specs, &fed, error)) return false;
  // One generator across inputs in graph order: the same values every time.
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> dist(0.f, 1.f);
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (fed[i]) continue;
    auto view = session.input(inputs[i].name);
    if (!view.ok()) continue;
    if (view->dtype == DType::kFloat32) {
      float* p = view->data<float>();
      for (int64_t k = 0; k < view->numel(); ++k) p[k] = dist(rng);
    } else {
      std::memset(view->ptr, 0, view->nbytes());
    }
  }
  return true;
}

bool save_inputs(const Session& session, const Model& model, const std::string& dir, std::vector<SavedInput>* out,
                 std::string* error) {
  const auto& inputs = model.inputs();
  for (size_t i = 0; i < inputs.size(); ++i) {
    auto view = session.input(inputs[i].name);
    if (!view.ok()) {
      *error = view.status().to_string();
      return false;
    }
    // Numbered file names: tensor names may hold characters a path cannot.
    SavedInput s{inputs[i].name, dir + "/input" + std::to_string(i) + ".npy"};
    if (Status st = write_npy(s.path, view->dtype, view->shape, view->ptr); !st.ok()) {
      *error = st.to_string();
      return false;
    }
    out->push_back(std::move(s));
  }
  return true;
}

}  // namespace synet::cli
