#include "bench_inputs.h"

#include <cstring>
#include <random>

#include "npy.h"

namespace synet::cli {

bool fill_inputs(Session& session, const Model& model, const std::vector<std::string>& specs, std::string* error) {
  const auto& inputs = model.inputs();
  std::vector<bool> fed(inputs.size(), false);
  for (const std::string& spec : specs) {
    std::string name, path;
    if (auto eq = spec.find('='); eq != std::string::npos) {
      name = spec.substr(0, eq);
      path = spec.substr(eq + 1);
    } else if (inputs.size() == 1) {
      name = inputs[0].name;
      path = spec;
    } else {
      *error = "the model has " + std::to_string(inputs.size()) + " inputs; write --input NAME=FILE.npy";
      return false;
    }
    auto view = session.input(name);
    if (!view.ok()) {
      *error = view.status().to_string();
      return false;
    }
    auto arr = read_npy(path);
    if (!arr.ok()) {
      *error = arr.status().to_string();
      return false;
    }
    if (arr->dtype != view->dtype || arr->shape != view->shape) {
      *error = "'" + path + "' holds " + dtype_name(arr->dtype) + " " + arr->shape.to_string() + " but input '" +
               name + "' is " + dtype_name(view->dtype) + " " + view->shape.to_string();
      return false;
    }
    std::memcpy(view->ptr, arr->data.data(), view->nbytes());
    for (size_t i = 0; i < inputs.size(); ++i)
      if (inputs[i].name == name) fed[i] = true;
  }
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
