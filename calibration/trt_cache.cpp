#include "trt_cache.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace synet::calib {

std::string trt_calibration_cache(const std::vector<std::pair<std::string, Range>>& ranges, const std::string& header) {
  std::string out = header + "\n";
  for (const auto& [name, r] : ranges) {
    float scale = std::max(std::fabs(r.lo), std::fabs(r.hi)) / 127.f;
    if (!(scale > 0.f)) scale = 1.f / 127.f;  // an all-zero tensor: any scale represents it
    uint32_t bits = 0;
    std::memcpy(&bits, &scale, sizeof bits);
    char hex[16];
    std::snprintf(hex, sizeof hex, "%08x", static_cast<unsigned>(bits));
    out += name + ": " + hex + "\n";
  }
  return out;
}

}  // namespace synet::calib
