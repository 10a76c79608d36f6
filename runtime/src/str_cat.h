// Small string helpers for error messages (GCC 12 has no std::format).
#pragma once

#include <sstream>
#include <string>

namespace synet {

template <class... Args>
std::string cat(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}

}  // namespace synet
