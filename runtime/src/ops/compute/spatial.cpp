#include "ops/compute/spatial.h"

#include <string>

#include "ops/compute/compute_common.h"
#include "str_cat.h"

namespace synet::compute {

namespace {
std::string ints_str(const std::vector<int64_t>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += cat(i ? "," : "", v[i]);
  return s + "]";
}

// Limits keep (k-1)*d + 1, in + pads and o*s far below int64 overflow.
constexpr int64_t kMaxWindowParam = int64_t{1} << 24;
}  // namespace

Status read_pair(const NodeView& v, const char* attr, int64_t fallback, int64_t out[2]) {
  out[0] = out[1] = fallback;
  const Attribute* a = v.node.find_attr(attr);
  if (a == nullptr) return {};
  if (a->ints.size() != 2)
    return Unsupported(cat(v.where(), "attribute '", attr, "' = ", ints_str(a->ints),
                           " must have 2 values (only 2-D spatial ops are supported)"));
  for (int i = 0; i < 2; ++i) {
    const int64_t x = a->ints[static_cast<size_t>(i)];
    if (x < 1 || x > kMaxWindowParam)
      return InvalidModel(cat(v.where(), "attribute '", attr, "' = ", ints_str(a->ints), ": value ", x,
                              " must be in 1..", kMaxWindowParam));
    out[i] = x;
  }
  return {};
}

Status resolve_window(const NodeView& v, int64_t in_h, int64_t in_w, const int64_t kernel[2],
                      const WindowOptions& opts, Window2D* w) {
  for (int i = 0; i < 2; ++i) {
    if (kernel[i] < 1 || kernel[i] > kMaxWindowParam)
      return InvalidModel(cat(v.where(), "kernel extent ", kernel[i], " on spatial axis ", i, " must be in 1..",
                              kMaxWindowParam));
    w->kernel[i] = kernel[i];
  }
  SYNET_RETURN_IF_ERROR(read_pair(v, "strides", 1, w->stride));
  SYNET_RETURN_IF_ERROR(read_pair(v, "dilations", 1, w->dilation));
  if (!opts.allow_dilations && (w->dilation[0] != 1 || w->dilation[1] != 1))
    return Unsupported(cat(v.where(), "attribute 'dilations' other than [1,1] is not supported for this op"));

  const std::string auto_pad = v.node.attr_string("auto_pad", "NOTSET");
  const int64_t ceil_mode = v.node.attr_int("ceil_mode", 0);
  if (ceil_mode != 0 && ceil_mode != 1)
    return InvalidModel(cat(v.where(), "attribute 'ceil_mode' = ", ceil_mode, " must be 0 or 1"));
  if (ceil_mode == 1 && !opts.allow_ceil_mode)
    return Unsupported(cat(v.where(), "attribute 'ceil_mode' is not supported for this op"));

  const Attribute* pads = v.node.find_attr("pads");
  const int64_t in[2] = {in_h, in_w};
  int64_t ext[2];
  for (int i = 0; i < 2; ++i) ext[i] = (w->kernel[i] - 1) * w->dilation[i] + 1;

  if (auto_pad == "NOTSET") {
    if (pads != nullptr) {
      if (pads->ints.size() != 4)
        return InvalidModel(cat(v.where(), "attribute 'pads' = ", ints_str(pads->ints),
                                " must have 4 values [top,left,bottom,right]"));
      for (int64_t p : pads->ints)
        if (p < 0 || p > kMaxWindowParam)
          return InvalidModel(cat(v.where(), "attribute 'pads' = ", ints_str(pads->ints), ": value ", p,
                                  " must be in 0..", kMaxWindowParam));
      w->pad_begin[0] = pads->ints[0];
      w->pad_begin[1] = pads->ints[1];
      w->pad_end[0] = pads->ints[2];
      w->pad_end[1] = pads->ints[3];
    }
    for (int i = 0; i < 2; ++i) {
      const int64_t span = in[i] + w->pad_begin[i] + w->pad_end[i] - ext[i];
      if (span < 0)
        return InvalidModel(cat(v.where(), "kernel extent ", ext[i], " (kernel ", w->kernel[i], ", dilation ",
                                w->dilation[i], ") on spatial axis ", i, " is larger than the padded input ",
                                in[i] + w->pad_begin[i] + w->pad_end[i], " (input ", in[i], ", pads ",
                                w->pad_begin[i], "+", w->pad_end[i], ")"));
      int64_t o = (ceil_mode ? (span + w->stride[i] - 1) / w->stride[i] : span / w->stride[i]) + 1;
      // PyTorch/ONNX: in ceil mode a window may not start inside the end padding.
      if (ceil_mode && (o - 1) * w->stride[i] >= in[i] + w->pad_begin[i]) --o;
      w->out[i] = o;
    }
  } else if (auto_pad == "VALID") {
    if (pads != nullptr)
      for (int64_t p : pads->ints)
        if (p != 0)
          return InvalidModel(cat(v.where(), "attribute 'pads' = ", ints_str(pads->ints),
                                  " conflicts with auto_pad = VALID"));
    for (int i = 0; i < 2; ++i) {
      if (in[i] < ext[i])
        return InvalidModel(cat(v.where(), "kernel extent ", ext[i], " on spatial axis ", i,
                                " is larger than the input ", in[i], " (auto_pad = VALID)"));
      w->out[i] = (in[i] - ext[i]) / w->stride[i] + 1;
    }
  } else if (auto_pad == "SAME_UPPER" || auto_pad == "SAME_LOWER") {
    for (int i = 0; i < 2; ++i) {
      w->out[i] = (in[i] + w->stride[i] - 1) / w->stride[i];
      int64_t total = (w->out[i] - 1) * w->stride[i] + ext[i] - in[i];
      if (total < 0) total = 0;
      const int64_t small = total / 2;
      w->pad_begin[i] = auto_pad == "SAME_UPPER" ? small : total - small;
      w->pad_end[i] = total - w->pad_begin[i];
    }
  } else {
    return InvalidModel(cat(v.where(), "attribute 'auto_pad' = '", auto_pad,
                            "' is not one of NOTSET, SAME_UPPER, SAME_LOWER, VALID"));
  }

  for (int i = 0; i < 2; ++i) {
    if (w->out[i] < 1 || in[i] < 1)
      return InvalidModel(cat(v.where(), "empty output on spatial axis ", i, " (input ", in[i], ", kernel extent ",
                              ext[i], ")"));
    if (opts.pads_smaller_than_kernel && (w->pad_begin[i] >= ext[i] || w->pad_end[i] >= ext[i]))
      return InvalidModel(cat(v.where(), "attribute 'pads' ", w->pad_begin[i], "+", w->pad_end[i],
                              " on spatial axis ", i, " must be smaller than the kernel extent ", ext[i]));
  }
  return {};
}

}  // namespace synet::compute
