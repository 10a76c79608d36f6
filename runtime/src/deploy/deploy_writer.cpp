#include "deploy/deploy_writer.h"

#include <array>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "deploy/crc32c.h"
#include "deploy/deploy_format.h"
#include "deploy/deploy_reader.h"
#include "str_cat.h"

namespace synet {

namespace {

namespace df = deploy;

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::byte>* out) : out_(out) {}
  size_t pos() const { return out_->size(); }

  template <class T>
  void put(T v) {
    const size_t at = grow(sizeof(T));
    df::store_le<T>(out_->data() + at, v);
  }
  void put_f32(float v) { put<uint32_t>(std::bit_cast<uint32_t>(v)); }
  void put_string(const std::string& s) {
    put<uint32_t>(static_cast<uint32_t>(s.size()));
    const size_t at = grow(s.size());
    if (!s.empty()) std::memcpy(out_->data() + at, s.data(), s.size());
  }
  void put_bytes(const std::byte* p, size_t n) {
    const size_t at = grow(n);
    if (n != 0) std::memcpy(out_->data() + at, p, n);
  }
  void pad_to(uint64_t alignment) {
    while (pos() % alignment != 0) out_->push_back(std::byte{0});
  }
  template <class T>
  void patch(size_t at, T v) { df::store_le<T>(out_->data() + at, v); }

 private:
  size_t grow(size_t n) {
    const size_t at = out_->size();
    out_->resize(at + n);
    return at;
  }
  std::vector<std::byte>* out_;
};

uint64_t align_up(uint64_t v) { return (v + df::kAlignment - 1) / df::kAlignment * df::kAlignment; }

// The data bytes a constant contributes; 0 when its fields are invalid (only
// reachable with validation off, where the loader is expected to reject it).
uint64_t constant_bytes(const TensorInfo& t) {
  if (!t.is_constant() || t.data == nullptr || t.shape.rank < 0 || t.shape.rank > kMaxRank) return 0;
  uint64_t n = dtype_size(t.dtype);
  for (int d = 0; d < t.shape.rank; ++d) {
    if (t.shape[d] < 0) return 0;
    const auto dim = static_cast<uint64_t>(t.shape[d]);
    if (dim != 0 && n > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()) / dim) return 0;
    n *= dim;
  }
  return n;
}

constexpr uint64_t kU32Max = std::numeric_limits<uint32_t>::max();

Status check_encodable(const Graph& g) {
  const auto too_long = [](const std::string& s) { return s.size() > kU32Max; };
  if (g.tensors.size() > static_cast<size_t>(std::numeric_limits<int32_t>::max()) || g.nodes.size() > kU32Max ||
      g.inputs.size() > kU32Max || g.outputs.size() > kU32Max || g.metadata.size() > kU32Max)
    return InvalidArgument("graph has more than 2^31 tensors or 2^32 nodes/inputs/outputs/metadata entries");
  for (size_t i = 0; i < g.tensors.size(); ++i) {
    const TensorInfo& t = g.tensors[i];
    if (too_long(t.name)) return InvalidArgument(cat("tensor ", i, ": name longer than 2^32-1 bytes"));
    if (t.shape.rank < 0 || t.shape.rank > kMaxRank)
      return InvalidArgument(cat("tensor ", i, " '", t.name, "': rank ", t.shape.rank, " cannot be encoded"));
  }
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const Node& n = g.nodes[i];
    if (too_long(n.name) || n.inputs.size() > kU32Max || n.outputs.size() > kU32Max || n.attrs.size() > kU32Max)
      return InvalidArgument(cat("node ", i, ": name or input/output/attribute list too long to encode"));
    for (const Attribute& a : n.attrs)
      if (too_long(a.name) || too_long(a.s) || a.ints.size() > kU32Max || a.floats.size() > kU32Max)
        return InvalidArgument(cat("node ", i, " attribute '", a.name.substr(0, 64), "': too long to encode"));
  }
  for (const auto& [k, v] : g.metadata)
    if (too_long(k) || too_long(v)) return InvalidArgument("metadata entry longer than 2^32-1 bytes");
  return {};
}

void put_indices(ByteWriter& w, const std::vector<int32_t>& v) {
  w.put<uint32_t>(static_cast<uint32_t>(v.size()));
  for (int32_t i : v) w.put<int32_t>(i);
}

void put_attribute(ByteWriter& w, const Attribute& a) {
  w.put_string(a.name);
  w.put<uint8_t>(static_cast<uint8_t>(a.type));
  for (int k = 0; k < 3; ++k) w.put<uint8_t>(0);
  switch (a.type) {
    case AttrType::kInt: w.put<int64_t>(a.i); return;
    case AttrType::kFloat: w.put_f32(a.f); return;
    case AttrType::kString: w.put_string(a.s); return;
    case AttrType::kInts:
      w.put<uint32_t>(static_cast<uint32_t>(a.ints.size()));
      for (int64_t v : a.ints) w.put<int64_t>(v);
      return;
    case AttrType::kFloats:
      w.put<uint32_t>(static_cast<uint32_t>(a.floats.size()));
      for (float v : a.floats) w.put_f32(v);
      return;
  }
  // An unknown type (validation off): the 4-byte placeholder keeps the record
  // at its minimum size so the loader reaches the type check.
  w.put<uint32_t>(0);
}

}  // namespace

Expected<std::vector<std::byte>> serialize_deploy_file(const Graph& g, const WriteOptions& opt) {
  SYNET_RETURN_IF_ERROR(check_encodable(g));
  if (opt.validate) SYNET_RETURN_IF_ERROR(validate_graph_structure(g).with_context("cannot write deploy file: "));

  // Data layout first: each constant at an aligned offset inside the data section.
  std::vector<uint64_t> rel_offset(g.tensors.size(), 0);
  uint64_t data_size = 0;
  for (size_t i = 0; i < g.tensors.size(); ++i) {
    if (!g.tensors[i].is_constant()) continue;
    data_size = align_up(data_size);
    rel_offset[i] = data_size;
    data_size += constant_bytes(g.tensors[i]);
  }

  std::vector<std::byte> out;
  out.reserve(df::kHeaderSize + 64 * g.tensors.size() + 64 * g.nodes.size() + static_cast<size_t>(data_size) + 4096);
  ByteWriter w(&out);
  out.resize(df::kHeaderSize);  // filled in last, once every offset is known
  std::array<std::pair<uint64_t, uint64_t>, df::kSectionCount> sections{};
  const auto section = [&](df::Section s, size_t begin) {
    sections[static_cast<size_t>(s)] = {begin, w.pos() - begin};
  };

  size_t begin = w.pos();
  std::vector<size_t> offset_field(g.tensors.size(), 0);
  w.put<uint32_t>(static_cast<uint32_t>(g.tensors.size()));
  for (size_t i = 0; i < g.tensors.size(); ++i) {
    const TensorInfo& t = g.tensors[i];
    w.put_string(t.name);
    w.put<uint8_t>(static_cast<uint8_t>(t.dtype));
    w.put<uint8_t>(static_cast<uint8_t>(t.kind));
    w.put<uint8_t>(static_cast<uint8_t>(t.shape.rank));
    w.put<uint8_t>(0);
    for (int d = 0; d < t.shape.rank; ++d) w.put<int64_t>(t.shape[d]);
    offset_field[i] = w.pos();
    w.put<uint64_t>(0);  // patched once the data section's offset is known
    w.put<uint64_t>(t.is_constant() ? constant_bytes(t) : 0);
  }
  section(df::Section::kTensors, begin);

  begin = w.pos();
  w.put<uint32_t>(static_cast<uint32_t>(g.nodes.size()));
  for (const Node& n : g.nodes) {
    w.put_string(n.name);
    w.put<uint16_t>(static_cast<uint16_t>(n.op));
    w.put<uint16_t>(0);
    put_indices(w, n.inputs);
    put_indices(w, n.outputs);
    w.put<uint32_t>(static_cast<uint32_t>(n.attrs.size()));
    for (const Attribute& a : n.attrs) put_attribute(w, a);
  }
  section(df::Section::kNodes, begin);

  begin = w.pos();
  put_indices(w, g.inputs);
  put_indices(w, g.outputs);
  section(df::Section::kGraphIO, begin);

  begin = w.pos();
  w.put<uint32_t>(static_cast<uint32_t>(g.metadata.size()));
  for (const auto& [k, v] : g.metadata) {
    w.put_string(k);
    w.put_string(v);
  }
  section(df::Section::kMetadata, begin);

  w.pad_to(df::kAlignment);
  const uint64_t data_begin = w.pos();
  for (size_t i = 0; i < g.tensors.size(); ++i) {
    const TensorInfo& t = g.tensors[i];
    if (!t.is_constant()) continue;
    w.pad_to(df::kAlignment);
    const uint64_t abs = data_begin + rel_offset[i];
    w.patch<uint64_t>(offset_field[i], abs);
    w.put_bytes(t.data, static_cast<size_t>(constant_bytes(t)));
  }
  section(df::Section::kData, static_cast<size_t>(data_begin));

  std::byte* h = out.data();
  for (size_t i = 0; i < df::kMagic.size(); ++i) h[df::kOffMagic + i] = static_cast<std::byte>(df::kMagic[i]);
  df::store_le<uint16_t>(h + df::kOffMajor, df::kMajorVersion);
  df::store_le<uint16_t>(h + df::kOffMinor, df::kMinorVersion);
  df::store_le<uint32_t>(h + df::kOffHeaderSize, static_cast<uint32_t>(df::kHeaderSize));
  df::store_le<uint64_t>(h + df::kOffFileSize, out.size());
  df::store_le<uint32_t>(h + df::kOffFlags, 0);
  for (size_t s = 0; s < df::kSectionCount; ++s) {
    const size_t at = df::section_entry_offset(static_cast<df::Section>(s));
    df::store_le<uint64_t>(h + at, sections[s].first);
    df::store_le<uint64_t>(h + at + 8, sections[s].second);
  }
  uint32_t crc = crc32c(h, df::kOffChecksum);
  const size_t rest = df::kOffChecksum + df::kChecksumSize;
  crc = crc32c_extend(crc, h + rest, out.size() - rest);
  df::store_le<uint32_t>(h + df::kOffChecksum, crc);

  if (opt.validate) {
    ParseOptions po;
    po.require_aligned_buffer = false;  // a std::vector; only offsets matter here
    auto reparsed = parse_deploy_file(out, po);
    if (!reparsed.ok())
      return Internal(cat("deploy writer produced a file its own loader rejects: ", reparsed.status().message()));
  }
  return out;
}

Status write_deploy_file(const Graph& graph, const std::string& path, const WriteOptions& opt) {
  SYNET_ASSIGN_OR_RETURN(const std::vector<std::byte> bytes, serialize_deploy_file(graph, opt));
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) return IoError(cat("cannot create '", tmp, "': ", std::strerror(errno)));
  const size_t written = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), f);
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (written != bytes.size() || !closed) {
    std::remove(tmp.c_str());
    return IoError(cat("cannot write ", bytes.size(), " bytes to '", tmp, "': ",
                       std::strerror(written != bytes.size() ? write_errno : errno)));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    return IoError(cat("cannot rename '", tmp, "' to '", path, "': ", std::strerror(e)));
  }
  return {};
}

}  // namespace synet
