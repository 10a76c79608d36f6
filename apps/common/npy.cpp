#include "npy.h"

#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <string_view>

namespace synet {
namespace {

static_assert(std::endian::native == std::endian::little,
              "npy I/O copies little-endian data as is");

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicLen = 6;
// numpy pads the header so the data starts aligned; 64 keeps float data cache-aligned.
constexpr size_t kHeaderAlign = 64;

struct DescrEntry {
  const char* descr;
  DType dtype;
};
constexpr DescrEntry kDescrs[] = {
    {"<f4", DType::kFloat32}, {"<i8", DType::kInt64}, {"<i4", DType::kInt32},
    {"|u1", DType::kUint8},   {"|i1", DType::kInt8},  {"|b1", DType::kBool},
};

const char* descr_of(DType t) {
  for (const DescrEntry& e : kDescrs)
    if (e.dtype == t) return e.descr;
  return nullptr;
}

// Why a descr is refused and what to do instead; empty if it is one we take.
std::string descr_problem(std::string_view d) {
  for (const DescrEntry& e : kDescrs)
    if (d == e.descr) return {};
  std::string msg = "dtype '" + std::string(d) + "' is not supported";
  if (!d.empty() && d[0] == '>')
    msg += " (big-endian; save with arr.astype(arr.dtype.newbyteorder('<')))";
  else if (d == "<f8" || d == "<f2")
    msg += " (save with arr.astype(np.float32))";
  else if (d == "<u8" || d == "<u4" || d == "<i2" || d == "<u2")
    msg += " (save with arr.astype(np.int64) or np.int32)";
  msg += "; supported: <f4 <i8 <i4 |u1 |i1 |b1";
  return msg;
}

// A strict reader for the one Python literal numpy writes:
//   {'descr': '<f4', 'fortran_order': False, 'shape': (1, 3, 224, 224), }
class HeaderParser {
 public:
  explicit HeaderParser(std::string_view text) : s_(text) {}

  std::string error;  // first problem found, with the offset in the header text
  std::string descr;
  bool fortran_order = false;
  Shape shape;

  bool parse() {
    bool seen_descr = false, seen_order = false, seen_shape = false;
    skip_ws();
    if (!expect('{')) return false;
    skip_ws();
    while (peek() != '}') {
      std::string key;
      if (!parse_string(&key)) return false;
      skip_ws();
      if (!expect(':')) return false;
      skip_ws();
      if (key == "descr") {
        if (seen_descr) return fail("duplicate key 'descr'");
        seen_descr = true;
        if (!parse_string(&descr)) return false;
      } else if (key == "fortran_order") {
        if (seen_order) return fail("duplicate key 'fortran_order'");
        seen_order = true;
        if (!parse_bool(&fortran_order)) return false;
      } else if (key == "shape") {
        if (seen_shape) return fail("duplicate key 'shape'");
        seen_shape = true;
        if (!parse_shape()) return false;
      } else {
        return fail("unknown key '" + key + "' (expected descr, fortran_order, shape)");
      }
      skip_ws();
      if (peek() == ',') {
        ++pos_;
        skip_ws();
      } else if (peek() != '}') {
        return fail("expected ',' or '}'");
      }
    }
    ++pos_;
    if (!seen_descr) return fail("missing key 'descr'");
    if (!seen_order) return fail("missing key 'fortran_order'");
    if (!seen_shape) return fail("missing key 'shape'");
    // The rest is padding: spaces up to a final newline.
    while (pos_ < s_.size() && s_[pos_] == ' ') ++pos_;
    if (pos_ + 1 != s_.size() || s_[pos_] != '\n')
      return fail("expected only space padding and a final newline after the dictionary");
    return true;
  }

 private:
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skip_ws() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t')) ++pos_;
  }
  bool fail(const std::string& what) {
    if (error.empty()) error = what + " at header offset " + std::to_string(pos_);
    return false;
  }
  bool expect(char c) {
    if (peek() != c) return fail(std::string("expected '") + c + "'");
    ++pos_;
    return true;
  }
  bool parse_string(std::string* out) {
    const char q = peek();
    if (q != '\'' && q != '"') return fail("expected a quoted string");
    const size_t start = ++pos_;
    while (pos_ < s_.size() && s_[pos_] != q) {
      if (s_[pos_] == '\\' || s_[pos_] == '\n') return fail("unsupported character in string");
      ++pos_;
    }
    if (pos_ >= s_.size()) return fail("unterminated string");
    *out = std::string(s_.substr(start, pos_ - start));
    ++pos_;
    return true;
  }
  bool parse_bool(bool* out) {
    if (s_.substr(pos_, 4) == "True") {
      pos_ += 4;
      *out = true;
      return true;
    }
    if (s_.substr(pos_, 5) == "False") {
      pos_ += 5;
      *out = false;
      return true;
    }
    return fail("expected True or False");
  }
  bool parse_int(int64_t* out) {
    if (peek() < '0' || peek() > '9') return fail("expected a non-negative integer dimension");
    int64_t v = 0;
    while (peek() >= '0' && peek() <= '9') {
      const int d = peek() - '0';
      if (v > (std::numeric_limits<int64_t>::max() - d) / 10) return fail("dimension too large");
      v = v * 10 + d;
      ++pos_;
    }
    // Python 2 era writers emitted long literals like 3L.
    if (peek() == 'L') ++pos_;
    *out = v;
    return true;
  }
  bool parse_shape() {
    if (!expect('(')) return false;
    skip_ws();
    shape = Shape();
    bool had_comma = true;
    while (peek() != ')') {
      if (!had_comma) return fail("expected ',' between dimensions");
      if (shape.rank == kMaxRank)
        return fail("rank above " + std::to_string(kMaxRank) + " is not supported");
      int64_t d = 0;
      if (!parse_int(&d)) return false;
      shape[shape.rank++] = d;
      skip_ws();
      had_comma = peek() == ',';
      if (had_comma) ++pos_;
      skip_ws();
    }
    // Python spells a 1-tuple "(n,)"; "(n)" is just an int.
    if (shape.rank == 1 && !had_comma) return fail("a 1-d shape must be written '(n,)'");
    ++pos_;
    return true;
  }

  std::string_view s_;
  size_t pos_ = 0;
};

uint32_t read_le(const unsigned char* p, int n) {
  uint32_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

std::string header_text(DType dtype, const Shape& shape) {
  std::string dims;
  for (int i = 0; i < shape.rank; ++i) {
    if (i) dims += ", ";
    dims += std::to_string(shape[i]);
  }
  if (shape.rank == 1) dims += ',';
  return std::string("{'descr': '") + descr_of(dtype) + "', 'fortran_order': False, 'shape': (" +
         dims + "), }";
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace

Expected<NpyArray> parse_npy(const void* bytes, size_t nbytes, const std::string& what) {
  const auto* p = static_cast<const unsigned char*>(bytes);
  auto bad = [&](const std::string& msg) {
    return InvalidArgument("npy file '" + what + "': " + msg);
  };
  if (nbytes < kMagicLen + 2 || std::memcmp(p, kMagic, kMagicLen) != 0)
    return bad("not a .npy file (missing the \\x93NUMPY magic)");
  const int major = p[6], minor = p[7];
  if ((major != 1 && major != 2) || minor != 0)
    return bad("format version " + std::to_string(major) + "." + std::to_string(minor) +
               " is not supported (1.0 and 2.0 are)");
  const int len_bytes = major == 1 ? 2 : 4;
  const size_t prefix = kMagicLen + 2 + static_cast<size_t>(len_bytes);
  if (nbytes < prefix) return bad("truncated before the header length");
  const size_t header_len = read_le(p + kMagicLen + 2, len_bytes);
  if (header_len > nbytes - prefix)
    return bad("header length " + std::to_string(header_len) + " runs past the end of the file (" +
               std::to_string(nbytes) + " bytes)");

  HeaderParser hp(std::string_view(reinterpret_cast<const char*>(p + prefix), header_len));
  if (!hp.parse()) return bad("malformed header: " + hp.error);
  if (std::string why = descr_problem(hp.descr); !why.empty()) return Unsupported("npy file '" + what + "': " + why);
  if (hp.fortran_order)
    return Unsupported("npy file '" + what +
                       "': fortran_order=True is not supported; save np.ascontiguousarray(arr)");

  NpyArray out;
  for (const DescrEntry& e : kDescrs)
    if (hp.descr == e.descr) out.dtype = e.dtype;
  out.shape = hp.shape;
  const size_t item = dtype_size(out.dtype);
  const size_t data_bytes = nbytes - prefix - header_len;
  // Checked against the file size before anything is allocated, so a lying header
  // cannot ask for a huge buffer or overflow.
  constexpr size_t kOverflow = std::numeric_limits<size_t>::max();
  size_t want = item;
  for (int i = 0; i < out.shape.rank; ++i) {
    const auto d = static_cast<size_t>(out.shape[i]);
    if (d == 0) {
      want = 0;
      break;
    }
    want = want > kOverflow / d ? kOverflow : want * d;
  }
  if (want != data_bytes)
    return bad("shape " + out.shape.to_string() + " of " + dtype_name(out.dtype) + " needs " +
               (want == kOverflow ? std::string("more") : std::to_string(want)) +
               " data bytes but the file has " + std::to_string(data_bytes));
  const auto* data = p + prefix + header_len;
  if (out.dtype == DType::kBool) {
    for (size_t i = 0; i < data_bytes; ++i)
      if (data[i] > 1)
        return bad("bool element " + std::to_string(i) + " has byte value " + std::to_string(data[i]) +
                   " (must be 0 or 1)");
  }
  out.data.resize(data_bytes);
  if (data_bytes) std::memcpy(out.data.data(), data, data_bytes);
  return out;
}

Expected<NpyArray> read_npy(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) return IoError("cannot open npy file '" + path + "': " + std::strerror(errno));
  if (std::fseek(f.get(), 0, SEEK_END) != 0) return IoError("cannot seek in '" + path + "'");
  const long size = std::ftell(f.get());
  if (size < 0) return IoError("cannot size '" + path + "' (not a regular file?)");
  std::rewind(f.get());
  std::vector<unsigned char> bytes(static_cast<size_t>(size));
  if (size > 0 && std::fread(bytes.data(), 1, bytes.size(), f.get()) != bytes.size())
    return IoError("short read from '" + path + "'");
  return parse_npy(bytes.data(), bytes.size(), path);
}

Expected<std::vector<std::byte>> encode_npy(DType dtype, const Shape& shape, const void* data) {
  if (descr_of(dtype) == nullptr)
    return InvalidArgument(std::string("write_npy: dtype ") + dtype_name(dtype) + " has no .npy mapping");
  if (shape.rank < 0 || shape.rank > kMaxRank) return InvalidArgument("write_npy: invalid rank");
  for (int i = 0; i < shape.rank; ++i)
    if (shape[i] < 0) return InvalidArgument("write_npy: negative dimension in shape " + shape.to_string());
  const size_t data_bytes = static_cast<size_t>(shape.numel()) * dtype_size(dtype);
  if (data_bytes && !data) return InvalidArgument("write_npy: null data for a non-empty tensor");

  std::string header = header_text(dtype, shape);
  int major = 1;
  size_t prefix = kMagicLen + 2 + 2;
  // +1 for the terminating newline; version 2.0 only when 1.0's 16-bit length cannot hold it.
  if (prefix + header.size() + 1 + kHeaderAlign > 0xFFFF) {
    major = 2;
    prefix = kMagicLen + 2 + 4;
  }
  const size_t total_header = (prefix + header.size() + 1 + kHeaderAlign - 1) / kHeaderAlign * kHeaderAlign;
  header.append(total_header - prefix - header.size() - 1, ' ');
  header += '\n';

  std::vector<std::byte> out(total_header + data_bytes);
  std::memcpy(out.data(), kMagic, kMagicLen);
  out[6] = static_cast<std::byte>(major);
  out[7] = std::byte{0};
  const size_t hl = header.size();
  for (size_t i = 0; i < prefix - kMagicLen - 2; ++i) out[8 + i] = static_cast<std::byte>((hl >> (8 * i)) & 0xFF);
  std::memcpy(out.data() + prefix, header.data(), hl);
  if (data_bytes) std::memcpy(out.data() + total_header, data, data_bytes);
  return out;
}

Status write_npy(const std::string& path, DType dtype, const Shape& shape, const void* data) {
  SYNET_ASSIGN_OR_RETURN(std::vector<std::byte> bytes, encode_npy(dtype, shape, data));
  File f(std::fopen(path.c_str(), "wb"));
  if (!f) return IoError("cannot create npy file '" + path + "': " + std::strerror(errno));
  if (std::fwrite(bytes.data(), 1, bytes.size(), f.get()) != bytes.size())
    return IoError("short write to '" + path + "'");
  if (std::fclose(f.release()) != 0) return IoError("cannot finish writing '" + path + "'");
  return Status::Ok();
}

}  // namespace synet
