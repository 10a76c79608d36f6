#include "synet_bridge/candump_log.h"

#include <cerrno>
#include <cinttypes>
#include <cstring>

namespace synet::can {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool parse_hex_u32(std::string_view s, uint32_t& out) {
  if (s.empty() || s.size() > 8) return false;
  uint32_t v = 0;
  for (char c : s) {
    const int h = hex_value(c);
    if (h < 0) return false;
    v = (v << 4) | static_cast<uint32_t>(h);
  }
  out = v;
  return true;
}

Status bad(std::string_view line, const std::string& why) {
  return InvalidArgument("candump line '" + std::string(line.substr(0, 120)) + "': " + why);
}

bool is_space(char c) { return c == ' ' || c == '\t'; }

std::string_view next_token(std::string_view& s) {
  size_t i = 0;
  while (i < s.size() && is_space(s[i])) ++i;
  size_t j = i;
  while (j < s.size() && !is_space(s[j])) ++j;
  std::string_view tok = s.substr(i, j - i);
  s.remove_prefix(j);
  return tok;
}

}  // namespace

std::string format_candump_line(const CanFrame& f, int64_t time_us, std::string_view iface) {
  char head[64];
  const long long sec = static_cast<long long>(time_us / 1000000);
  const long long usec = static_cast<long long>(time_us % 1000000);
  std::snprintf(head, sizeof head, "(%010lld.%06lld) ", sec, usec);
  std::string s = head;
  s.append(iface);
  s.push_back(' ');
  char id[16];
  if (f.id & kCanErrFlag)
    std::snprintf(id, sizeof id, "%08" PRIX32 "#", f.id & (kCanEffMask | kCanErrFlag));
  else if (f.id & kCanEffFlag)
    std::snprintf(id, sizeof id, "%08" PRIX32 "#", f.id & kCanEffMask);
  else
    std::snprintf(id, sizeof id, "%03" PRIX32 "#", f.id & kCanSffMask);
  s += id;
  if (!f.fd && (f.id & kCanRtrFlag)) {
    s.push_back('R');
    if (f.len > 0 && f.len <= 8) s.push_back(static_cast<char>('0' + f.len));
    return s;
  }
  if (f.fd) {
    s.push_back('#');
    s.push_back(kHex[f.fd_flags & 0x0F]);
  }
  for (size_t i = 0; i < f.len; ++i) {
    s.push_back(kHex[f.data[i] >> 4]);
    s.push_back(kHex[f.data[i] & 0x0F]);
  }
  return s;
}

Status parse_candump_line(std::string_view line, LoggedFrame& out) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r' || is_space(line.back())))
    line.remove_suffix(1);
  const std::string_view whole = line;
  std::string_view rest = line;

  // (seconds.fraction)
  const std::string_view ts = next_token(rest);
  if (ts.size() < 4 || ts.front() != '(' || ts.back() != ')') return bad(whole, "expected '(seconds.micros)'");
  const std::string_view num = ts.substr(1, ts.size() - 2);
  const size_t dot = num.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot + 1 == num.size() || dot > 12)
    return bad(whole, "timestamp needs seconds.fraction");
  int64_t sec = 0, frac = 0, scale = 1000000;
  for (char c : num.substr(0, dot)) {
    if (c < '0' || c > '9') return bad(whole, "timestamp is not a number");
    sec = sec * 10 + (c - '0');
  }
  for (char c : num.substr(dot + 1)) {
    if (c < '0' || c > '9') return bad(whole, "timestamp is not a number");
    if (scale > 1) {  // digits past microseconds are dropped
      scale /= 10;
      frac += (c - '0') * scale;
    }
  }

  const std::string_view iface = next_token(rest);
  const std::string_view frame = next_token(rest);
  const std::string_view dir = next_token(rest);
  if (iface.empty() || frame.empty()) return bad(whole, "expected '(time) iface frame'");
  if (!(dir.empty() || dir == "R" || dir == "T" || dir == "r" || dir == "t") || !next_token(rest).empty())
    return bad(whole, "unexpected text after the frame");

  LoggedFrame r;
  r.time_us = sec * 1000000 + frac;
  r.iface = std::string(iface);
  CanFrame& f = r.frame;

  const size_t hash = frame.find('#');
  if (hash == std::string_view::npos) return bad(whole, "frame needs ID#DATA");
  uint32_t id = 0;
  if ((hash != 3 && hash != 8) || !parse_hex_u32(frame.substr(0, hash), id))
    return bad(whole, "ID must be 3 (standard) or 8 (extended) hex digits");
  if (hash == 3) {
    if (id > kCanSffMask) return bad(whole, "standard ID above 0x7FF");
    f.id = id;
  } else if (id & kCanErrFlag) {
    f.id = id & (kCanEffMask | kCanErrFlag);  // error frame: as can-utils, no EFF flag
  } else {
    if (id > kCanEffMask) return bad(whole, "extended ID above 0x1FFFFFFF");
    f.id = id | kCanEffFlag;
  }

  std::string_view data = frame.substr(hash + 1);
  size_t max_len = kClassicMaxLen;
  if (!data.empty() && data.front() == '#') {
    if (data.size() < 2 || hex_value(data[1]) < 0) return bad(whole, "CAN FD frame needs '##<flags hex digit>'");
    f.fd = true;
    f.fd_flags = static_cast<uint8_t>(hex_value(data[1]));
    data.remove_prefix(2);
    max_len = kFdMaxLen;
  } else if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
    f.id |= kCanRtrFlag;
    if (data.size() == 2 && data[1] >= '0' && data[1] <= '8') {
      f.len = static_cast<uint8_t>(data[1] - '0');
    } else if (data.size() != 1) {
      return bad(whole, "remote frame is 'R' or 'R<dlc 0..8>'");
    }
    out = std::move(r);
    return Status::Ok();
  } else if (const size_t us = data.find('_'); us != std::string_view::npos) {
    // Classic frame with a raw DLC 9..15 ("_<hex digit>"): keep the data only.
    if (us + 2 != data.size() || hex_value(data[us + 1]) < 9) return bad(whole, "bad '_<dlc>' suffix");
    data = data.substr(0, us);
  }

  size_t len = 0;
  for (size_t i = 0; i < data.size();) {
    if (data[i] == '.') {
      ++i;
      continue;
    }
    if (i + 1 >= data.size()) return bad(whole, "odd number of hex digits in the data");
    const int hi = hex_value(data[i]), lo = hex_value(data[i + 1]);
    if (hi < 0 || lo < 0) return bad(whole, "data is not hex");
    if (len == max_len) return bad(whole, "more than " + std::to_string(max_len) + " data bytes");
    f.data[len++] = static_cast<uint8_t>(hi << 4 | lo);
    i += 2;
  }
  if (!valid_can_length(len, f.fd)) return bad(whole, std::to_string(len) + " bytes is not a CAN FD length");
  f.len = static_cast<uint8_t>(len);
  out = std::move(r);
  return Status::Ok();
}

Expected<std::unique_ptr<CandumpReader>> CandumpReader::open(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return IoError("cannot open candump log '" + path + "': " + std::strerror(errno));
  return std::unique_ptr<CandumpReader>(new CandumpReader(f, path));
}

CandumpReader::~CandumpReader() { std::fclose(file_); }

Expected<bool> CandumpReader::next(LoggedFrame& out) {
  char buf[512];
  while (std::fgets(buf, sizeof buf, file_)) {
    ++line_;
    const size_t n = std::strlen(buf);
    if (n == sizeof buf - 1 && buf[n - 1] != '\n') return InvalidArgument(path_ + ":" + std::to_string(line_) + ": line too long");
    std::string_view s(buf, n);
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || is_space(s.back()))) s.remove_suffix(1);
    if (s.empty()) continue;
    Status st = parse_candump_line(s, out);
    if (!st.ok()) return std::move(st).with_context(path_ + ":" + std::to_string(line_) + ": ");
    return true;
  }
  if (std::ferror(file_)) return IoError("reading '" + path_ + "' failed");
  return false;
}

}  // namespace synet::can
