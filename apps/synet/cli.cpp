#include "cli.h"

#include <cerrno>
#include <cstdlib>

namespace synet::cli {

std::string ParsedArgs::get(const std::string& name, const std::string& fallback) const {
  auto it = values.find(name);
  return (it == values.end() || it->second.empty()) ? fallback : it->second.back();
}

const std::vector<std::string>& ParsedArgs::all(const std::string& name) const {
  static const std::vector<std::string> kEmpty;
  auto it = values.find(name);
  return it == values.end() ? kEmpty : it->second;
}

bool parse_args(int argc, char** argv, const std::vector<FlagSpec>& specs, ParsedArgs* out, std::string* error) {
  for (int i = 0; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      out->values["--help"].push_back("");
      continue;
    }
    if (arg.size() > 1 && arg[0] == '-') {
      std::string value;
      bool inline_value = false;
      if (auto eq = arg.find('='); arg.rfind("--", 0) == 0 && eq != std::string::npos) {
        value = arg.substr(eq + 1);
        arg = arg.substr(0, eq);
        inline_value = true;
      }
      const FlagSpec* spec = nullptr;
      for (const auto& s : specs)
        if (arg == s.name || (!s.alias.empty() && arg == s.alias)) spec = &s;
      if (spec == nullptr) {
        *error = "unknown option '" + arg + "'";
        return false;
      }
      if (spec->takes_value && !inline_value) {
        if (i + 1 >= argc) {
          *error = "option '" + arg + "' needs a value";
          return false;
        }
        value = argv[++i];
      }
      auto& slot = out->values[spec->name];
      if (!spec->repeated && !slot.empty()) {
        *error = "option '" + spec->name + "' given twice";
        return false;
      }
      slot.push_back(value);
      continue;
    }
    out->positional.push_back(arg);
  }
  return true;
}

std::string format_flags(const std::vector<FlagSpec>& specs) {
  std::string s;
  for (const auto& f : specs) {
    std::string left = "  " + f.name + (f.alias.empty() ? "" : ", " + f.alias) + (f.takes_value ? " VALUE" : "");
    if (left.size() < 28) left.resize(28, ' ');
    s += left + " " + f.help + (f.repeated ? " (repeatable)" : "") + "\n";
  }
  s += "  --help, -h                   show this help\n";
  return s;
}

bool parse_int(const std::string& s, long long min_value, long long max_value, long long* out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || end == nullptr || *end != '\0' || v < min_value || v > max_value) return false;
  *out = v;
  return true;
}

}  // namespace synet::cli
