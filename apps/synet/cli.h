// Minimal argument handling shared by the `synet` subcommands: each command
// declares its flags; unknown flags and missing values are errors, never
// ignored.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace synet::cli {

struct FlagSpec {
  std::string name;   // "--output"
  std::string alias;  // "-o" or ""
  bool takes_value = true;
  bool repeated = false;
  std::string help;
};

struct ParsedArgs {
  std::vector<std::string> positional;
  std::map<std::string, std::vector<std::string>> values;  // by canonical name
  bool has(const std::string& name) const { return values.count(name) > 0; }
  std::string get(const std::string& name, const std::string& fallback = "") const;
  const std::vector<std::string>& all(const std::string& name) const;
};

// Returns false and fills *error on a bad command line. `--help` sets
// values["--help"].
bool parse_args(int argc, char** argv, const std::vector<FlagSpec>& specs, ParsedArgs* out, std::string* error);
std::string format_flags(const std::vector<FlagSpec>& specs);

// Parses a positive integer flag value; false on junk.
bool parse_int(const std::string& s, long long min_value, long long max_value, long long* out);

}  // namespace synet::cli
