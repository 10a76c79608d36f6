#include "npy_inputs.h"

#include <cstring>

#include "npy.h"

namespace synet::cli {

bool load_npy_inputs(Session& session, const Model& model, const std::vector<std::string>& specs,
                     std::vector<bool>* fed, std::string* error) {
  const auto& inputs = model.inputs();
  fed->assign(inputs.size(), false);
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
      if (inputs[i].name == name) (*fed)[i] = true;
  }
  return true;
}

}  // namespace synet::cli
