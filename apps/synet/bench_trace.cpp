#include "bench_trace.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "bench_stats.h"

namespace synet::cli {

std::string chrome_trace_json(const std::vector<NodeLabel>& labels, std::span<const int64_t> times_ns,
                              const std::string& model_path, int threads) {
  const std::string pid = std::to_string(static_cast<long>(::getpid()));
  std::string s = "{\"displayTimeUnit\":\"ms\",\"otherData\":{\"model\":" + json_string(model_path) +
                  ",\"threads\":" + std::to_string(threads) + "},\"traceEvents\":[";
  // Metadata events name the lanes in the viewer.
  s += "{\"name\":\"process_name\",\"ph\":\"M\",\"pid\":" + pid + ",\"tid\":0,\"args\":{\"name\":\"synet " +
       json_string(model_path).substr(1) + "}}";
  s += ",{\"name\":\"thread_name\",\"ph\":\"M\",\"pid\":" + pid + ",\"tid\":0,\"args\":{\"name\":\"run()\"}}";
  // Chrome traces count in microseconds; keep sub-µs precision as fractions.
  double ts_us = 0;
  for (size_t n = 0; n < labels.size() && n < times_ns.size(); ++n) {
    const double dur_us = static_cast<double>(times_ns[n]) / 1e3;
    const NodeLabel& l = labels[n];
    char num[64];
    std::snprintf(num, sizeof num, "\"ts\":%.3f,\"dur\":%.3f", ts_us, dur_us);
    s += ",{\"name\":" + json_string(l.op + " " + l.name) + ",\"cat\":" + json_string(l.type) +
         ",\"ph\":\"X\"," + num + ",\"pid\":" + pid + ",\"tid\":0,\"args\":{\"index\":" + std::to_string(n) +
         ",\"op\":" + json_string(l.op) + ",\"node\":" + json_string(l.name) + ",\"macs\":" +
         std::to_string(l.macs) + ",\"gflops\":" + json_number(gflops(l.macs, dur_us / 1e3)) + "}}";
    ts_us += dur_us;
  }
  return s + "]}\n";
}

bool write_chrome_trace(const std::string& path, const std::vector<NodeLabel>& labels,
                        std::span<const int64_t> times_ns, const std::string& model_path, int threads,
                        std::string* error) {
  const std::string doc = chrome_trace_json(labels, times_ns, model_path, threads);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    *error = "cannot write '" + path + "': " + std::strerror(errno);
    return false;
  }
  const bool ok = std::fwrite(doc.data(), 1, doc.size(), f) == doc.size();
  if (std::fclose(f) != 0 || !ok) {
    *error = "cannot write '" + path + "': " + std::strerror(errno);
    return false;
  }
  return true;
}

}  // namespace synet::cli
