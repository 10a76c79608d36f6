#include "synet_bridge/log_transport.h"

#include <cerrno>
#include <cstring>

#include "synet_bridge/candump_log.h"

namespace synet::can {

Expected<std::unique_ptr<LogTransport>> LogTransport::open(const std::string& path, std::string iface, bool fd) {
  if (path.empty()) return InvalidArgument("log: needs a file name (log:FILE)");
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return IoError("cannot create CAN log '" + path + "': " + std::strerror(errno));
  return std::unique_ptr<LogTransport>(new LogTransport(f, path, std::move(iface), fd));
}

LogTransport::~LogTransport() { std::fclose(file_); }

WriteResult LogTransport::write(const CanFrame& f) {
  if ((f.fd && !fd_) || !valid_can_length(f.len, f.fd)) {
    counters_.write_errors++;
    return WriteResult::kFailed;
  }
  std::string line = format_candump_line(f, realtime_us(), iface_);
  line.push_back('\n');
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0) {
    counters_.write_errors++;
    return WriteResult::kFailed;
  }
  counters_.frames_written++;
  return WriteResult::kOk;
}

}  // namespace synet::can
