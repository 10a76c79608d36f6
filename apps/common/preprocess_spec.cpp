#include "preprocess_spec.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "synet/synet.h"

namespace synet::app {

namespace {

bool parse_float(const std::string& s, float* out) {
  char* end = nullptr;
  const float v = std::strtof(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

bool parse_triple(const std::string& s, std::array<float, 3>* out) {
  std::array<float, 3> v{};
  std::stringstream ss(s);
  std::string item;
  int n = 0;
  while (std::getline(ss, item, ',')) {
    if (n == 3 || !parse_float(item, &v[static_cast<size_t>(n)])) return false;
    ++n;
  }
  if (n != 3) return false;
  *out = v;
  return true;
}

std::string triple(const std::array<float, 3>& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.6g,%.6g,%.6g", v[0], v[1], v[2]);
  return buf;
}

}  // namespace

std::string PreprocessSpec::describe() const {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%dx%d %s, %s, x%.6g, mean %s, std %s", width, height,
                letterbox ? "letterbox" : "stretch", rgb ? "RGB" : "BGR", scale, triple(mean).c_str(),
                triple(stddev).c_str());
  return buf;
}

std::vector<std::pair<std::string, std::string>> preprocess_to_metadata(const PreprocessSpec& s) {
  char scale[32], pad[32];
  std::snprintf(scale, sizeof scale, "%.9g", s.scale);
  std::snprintf(pad, sizeof pad, "%.9g", s.pad_value);
  return {{"preprocess.size", std::to_string(s.width) + "x" + std::to_string(s.height)},
          {"preprocess.resize", s.letterbox ? "letterbox" : "stretch"},
          {"preprocess.channels", s.rgb ? "RGB" : "BGR"},
          {"preprocess.scale", scale},
          {"preprocess.mean", triple(s.mean)},
          {"preprocess.std", triple(s.stddev)},
          {"preprocess.pad", pad}};
}

Expected<PreprocessSpec> preprocess_from_metadata(const std::vector<std::pair<std::string, std::string>>& kv,
                                                  PreprocessSpec s) {
  for (const auto& [key, value] : kv) {
    if (key.rfind("preprocess.", 0) != 0) continue;
    const std::string k = key.substr(11);
    auto bad = [&](const char* want) {
      return InvalidArgument("preprocessing '" + key + "' = '" + value + "': expected " + want);
    };
    if (k == "size") {
      int w = 0, h = 0;
      char x = 0, extra = 0;
      if (std::sscanf(value.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w <= 0 || h <= 0 ||
          w > 16384 || h > 16384)
        return bad("WIDTHxHEIGHT, e.g. 320x240");
      s.width = w;
      s.height = h;
    } else if (k == "resize") {
      if (value != "stretch" && value != "letterbox") return bad("'stretch' or 'letterbox'");
      s.letterbox = value == "letterbox";
    } else if (k == "channels") {
      if (value != "RGB" && value != "BGR") return bad("'RGB' or 'BGR'");
      s.rgb = value == "RGB";
    } else if (k == "scale") {
      if (!parse_float(value, &s.scale) || s.scale == 0.f) return bad("a non-zero number, e.g. 0.00392157 (1/255)");
    } else if (k == "mean") {
      if (!parse_triple(value, &s.mean)) return bad("three numbers, e.g. 0.485,0.456,0.406");
    } else if (k == "std") {
      if (!parse_triple(value, &s.stddev) || s.stddev[0] == 0.f || s.stddev[1] == 0.f || s.stddev[2] == 0.f)
        return bad("three non-zero numbers, e.g. 0.229,0.224,0.225");
    } else if (k == "pad") {
      if (!parse_float(value, &s.pad_value)) return bad("a number");
    } else {
      return InvalidArgument("unknown preprocessing key '" + key +
                             "' (known: size, resize, channels, scale, mean, std, pad)");
    }
  }
  return s;
}

Expected<PreprocessSpec> preprocess_from_model(const Model& model) {
  PreprocessSpec s;
  if (model.inputs().empty()) return InvalidModel("the model has no inputs");
  const TensorDesc& in = model.inputs()[0];
  if (in.dtype != DType::kFloat32 || in.shape.rank != 4 || in.shape[0] != 1 || in.shape[1] != 3)
    return Unsupported("input '" + in.name + "' has shape " + in.shape.to_string() +
                       "; image pipelines need a float32 [1, 3, H, W] input");
  s.width = static_cast<int>(in.shape[3]);
  s.height = static_cast<int>(in.shape[2]);
  std::vector<std::pair<std::string, std::string>> kv;
  for (const char* k : {"size", "resize", "channels", "scale", "mean", "std", "pad"}) {
    const std::string key = std::string("preprocess.") + k;
    const std::string_view v = model.metadata(key);
    if (!v.empty()) kv.emplace_back(key, std::string(v));
  }
  SYNET_ASSIGN_OR_RETURN(PreprocessSpec out, preprocess_from_metadata(kv, s));
  if (out.width != s.width || out.height != s.height)
    return InvalidModel("the model's metadata says preprocess.size " + std::to_string(out.width) + "x" +
                        std::to_string(out.height) + " but input '" + in.name + "' is " + in.shape.to_string());
  return out;
}

}  // namespace synet::app
