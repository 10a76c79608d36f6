#include "deploy/deploy_reader.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include "deploy/crc32c.h"
#include "deploy/deploy_format.h"
#include "str_cat.h"

namespace synet {

namespace {

namespace df = deploy;

struct Range {
  uint64_t offset = 0;
  uint64_t size = 0;
  uint64_t end() const { return offset + size; }  // only after the range is validated
};

// Decodes one section front to back. Errors are sticky: after the first one
// every read yields zero, so record loops run out quickly (all counts read as
// 0) and the caller reports the first problem, with where it happened.
class SectionReader {
 public:
  SectionReader(std::span<const std::byte> file, Range r, const char* section)
      : p_(file.data() + r.offset), size_(static_cast<size_t>(r.size)), base_(r.offset), section_(section) {}

  void set_record(const char* kind, size_t index) {
    rec_kind_ = kind;
    rec_index_ = index;
    rec_name_.clear();
    has_name_ = false;
  }
  void set_record_name(const std::string& name) {
    rec_name_ = name;
    has_name_ = true;
  }

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  size_t remaining() const { return size_ - pos_; }

  template <class T>
  T read(const char* field) {
    if (!ok()) return T{};
    if (remaining() < sizeof(T)) {
      fail(cat(field, ": needs ", sizeof(T), " bytes, only ", remaining(), " left in the section"));
      return T{};
    }
    const T v = df::load_le<T>(p_ + pos_);
    pos_ += sizeof(T);
    return v;
  }
  float read_f32(const char* field) { return std::bit_cast<float>(read<uint32_t>(field)); }

  // Reserved bytes are zero today so that a later minor version can give them
  // a meaning without old files becoming ambiguous.
  void read_reserved(const char* field, size_t n) {
    for (size_t i = 0; i < n && ok(); ++i) {
      const auto b = read<uint8_t>(field);
      if (ok() && b != 0) fail(cat(field, ": reserved byte is ", unsigned{b}, ", must be 0"));
    }
  }

  std::string read_string(const char* field) {
    const uint32_t n = read<uint32_t>(field);
    if (!ok()) return {};
    if (n > remaining()) {
      fail(cat(field, ": string length ", n, " runs past the section end (", remaining(), " bytes left)"));
      return {};
    }
    std::string s(reinterpret_cast<const char*>(p_ + pos_), n);
    pos_ += n;
    return s;
  }

  // A count of elements that take at least `min_bytes` each. Bounding it by
  // the bytes left means a forged count of 2^32 cannot make us allocate more
  // than a small multiple of the file size.
  uint32_t read_count(const char* field, size_t min_bytes) {
    const uint32_t n = read<uint32_t>(field);
    if (!ok()) return 0;
    if (n > remaining() / min_bytes) {
      fail(cat(field, " is ", n, ", which needs at least ", uint64_t{n} * min_bytes, " bytes, but only ",
               remaining(), " are left in the section"));
      return 0;
    }
    return n;
  }

  void expect_consumed() {
    if (ok() && remaining() != 0) {
      set_record(nullptr, 0);
      fail(cat(remaining(), " unparsed bytes after the last record (section size ", size_, ")"));
    }
  }

  void fail(const std::string& msg) {
    if (!ok()) return;
    std::string where = cat(section_, " section");
    if (rec_kind_ != nullptr) where += cat(", ", rec_kind_, " ", rec_index_);
    if (has_name_) where += cat(" '", rec_name_, "'");
    status_ = InvalidModel(cat(where, " (file offset ", base_ + pos_, "): ", msg));
  }

 private:
  const std::byte* p_;
  size_t size_;
  size_t pos_ = 0;
  uint64_t base_;
  const char* section_;
  const char* rec_kind_ = nullptr;
  size_t rec_index_ = 0;
  std::string rec_name_;
  bool has_name_ = false;
  Status status_;
};

std::string tensor_label(size_t index, std::string_view name) { return cat("tensor ", index, " '", name, "'"); }

std::string node_label(size_t index, const Node& n) {
  return cat("node ", index, " '", n.name, "' (", op_type_name(n.op), ")");
}

// Field checks shared by the file parser and validate_graph_structure.
// Writes the tensor's byte size, known not to overflow, to `nbytes_out`.
Status check_tensor_fields(const TensorInfo& t, size_t index, uint64_t* nbytes_out) {
  const auto dtype = static_cast<uint8_t>(t.dtype);
  if (dtype == 0 || dtype >= kDTypeCount)
    return InvalidModel(cat(tensor_label(index, t.name), ": dtype ", unsigned{dtype},
                            " is not a known element type (valid 1..", kDTypeCount - 1, ")"));
  const auto kind = static_cast<uint8_t>(t.kind);
  if (kind >= kTensorKindCount)
    return InvalidModel(cat(tensor_label(index, t.name), ": kind ", unsigned{kind},
                            " is not a known tensor kind (valid 0..", kTensorKindCount - 1, ")"));
  if (t.shape.rank < 0 || t.shape.rank > kMaxRank)
    return InvalidModel(cat(tensor_label(index, t.name), ": rank ", t.shape.rank, " exceeds the maximum ", kMaxRank));
  // Bounded so that nbytes() (int64 numel times the element size, as size_t)
  // and every offset the planner derives from it stay representable.
  constexpr uint64_t kMaxBytes = static_cast<uint64_t>(std::numeric_limits<int64_t>::max());
  const uint64_t elem = dtype_size(t.dtype);
  uint64_t nbytes = elem;
  for (int d = 0; d < t.shape.rank; ++d) {
    const int64_t dim = t.shape[d];
    if (dim < 0)
      return InvalidModel(cat(tensor_label(index, t.name), ": dimension ", d, " is ", dim,
                              "; dims must be >= 0 (shape ", t.shape.to_string(), ")"));
    const auto udim = static_cast<uint64_t>(dim);
    if (udim != 0 && nbytes > kMaxBytes / udim)
      return InvalidModel(cat(tensor_label(index, t.name), ": shape ", t.shape.to_string(), " of ",
                              dtype_name(t.dtype), " is larger than ", kMaxBytes, " bytes"));
    nbytes *= udim;
  }
  *nbytes_out = nbytes;
  return {};
}

struct Header {
  uint16_t major = 0;
  uint16_t minor = 0;
  uint32_t header_size = 0;
  std::array<Range, df::kSectionCount> sections{};
  const Range& section(df::Section s) const { return sections[static_cast<size_t>(s)]; }
};

Expected<Header> parse_header(std::span<const std::byte> file, const ParseOptions& opt) {
  const size_t size = file.size();
  if (size >= df::kMagic.size()) {
    for (size_t i = 0; i < df::kMagic.size(); ++i) {
      if (static_cast<char>(file[i]) != df::kMagic[i])
        return InvalidModel("not a .synet deploy file: it does not start with the magic bytes \"SYNET-RT\"");
    }
  }
  if (size < df::kHeaderSize)
    return InvalidModel(cat("file is ", size, " bytes, smaller than the ", df::kHeaderSize,
                            "-byte .synet header (truncated?)"));
  Header h;
  h.major = df::load_le<uint16_t>(file.data() + df::kOffMajor);
  h.minor = df::load_le<uint16_t>(file.data() + df::kOffMinor);
  if (h.major != df::kMajorVersion)
    return Unsupported(cat("deploy file format version ", h.major, ".", h.minor, " is not supported: this runtime reads version ",
                           df::kMajorVersion, ".x (up to ", df::kMajorVersion, ".", df::kMinorVersion,
                           "); re-export the model with a matching synet tool"));
  h.header_size = df::load_le<uint32_t>(file.data() + df::kOffHeaderSize);
  if (h.header_size < df::kHeaderSize || h.header_size > size)
    return InvalidModel(cat("header size field is ", h.header_size, "; it must be at least ", df::kHeaderSize,
                            " and at most the file size ", size));
  const uint64_t declared = df::load_le<uint64_t>(file.data() + df::kOffFileSize);
  if (declared != size)
    return InvalidModel(cat("header declares a file size of ", declared, " bytes but the file has ", size,
                            " bytes (truncated or padded?)"));
  if (opt.verify_checksum) {
    const uint32_t stored = df::load_le<uint32_t>(file.data() + df::kOffChecksum);
    uint32_t crc = crc32c(file.data(), df::kOffChecksum);
    const size_t rest = df::kOffChecksum + df::kChecksumSize;
    crc = crc32c_extend(crc, file.data() + rest, size - rest);
    if (crc != stored)
      return InvalidModel(cat("checksum mismatch: header says CRC-32C 0x", std::hex, stored, ", file contents give 0x",
                              crc, std::dec, "; the file is corrupted (re-copy it)"));
  }
  const uint32_t flags = df::load_le<uint32_t>(file.data() + df::kOffFlags);
  if (flags != 0) return InvalidModel(cat("header flags are 0x", std::hex, flags, std::dec, "; version 1 defines none"));
  // Later minors may use the reserved header bytes; this minor's own files must keep them zero.
  if (h.minor <= df::kMinorVersion) {
    for (size_t i = df::kOffSections + 16 * df::kSectionCount; i < df::kHeaderSize; ++i)
      if (file[i] != std::byte{0}) return InvalidModel(cat("reserved header byte ", i, " is not 0"));
  }

  for (size_t s = 0; s < df::kSectionCount; ++s) {
    const size_t at = df::section_entry_offset(static_cast<df::Section>(s));
    Range& r = h.sections[s];
    r.offset = df::load_le<uint64_t>(file.data() + at);
    r.size = df::load_le<uint64_t>(file.data() + at + 8);
    const char* name = df::kSectionNames[s];
    // Written as comparisons against what is left, never as offset + size,
    // which could wrap around for offsets near 2^64.
    if (r.offset < h.header_size || r.offset > size || r.size > size - r.offset)
      return InvalidModel(cat(name, " section [offset ", r.offset, ", ", r.size, " bytes) is not inside the file body [",
                              h.header_size, ", ", size, ")"));
  }
  const Range& data = h.section(df::Section::kData);
  if (data.offset % df::kAlignment != 0)
    return InvalidModel(cat("data section offset ", data.offset, " is not a multiple of ", df::kAlignment));

  std::array<size_t, df::kSectionCount> order{};
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return h.sections[a].offset < h.sections[b].offset; });
  // Empty sections own no bytes; skipping them keeps an empty one sorted
  // between two others from hiding their overlap.
  size_t prev = df::kSectionCount;
  for (size_t i : order) {
    if (h.sections[i].size == 0) continue;
    if (prev != df::kSectionCount && h.sections[prev].end() > h.sections[i].offset)
      return InvalidModel(cat(df::kSectionNames[prev], " section [offset ", h.sections[prev].offset, ", ",
                              h.sections[prev].size, " bytes) overlaps the ", df::kSectionNames[i],
                              " section at offset ", h.sections[i].offset));
    prev = i;
  }
  return h;
}

Status parse_tensors(std::span<const std::byte> file, const Header& h, Graph* g) {
  SectionReader r(file, h.section(df::Section::kTensors), "tensors");
  const Range& data = h.section(df::Section::kData);
  const uint32_t count = r.read_count("tensor count", df::kMinTensorBytes);
  if (count > static_cast<uint32_t>(std::numeric_limits<int32_t>::max()))
    return InvalidModel(cat("tensors section: ", count, " tensors exceed the limit of 2^31-1"));
  g->tensors.reserve(count);
  for (uint32_t i = 0; i < count && r.ok(); ++i) {
    r.set_record("tensor", i);
    TensorInfo t;
    t.name = r.read_string("name");
    r.set_record_name(t.name);
    const auto dtype = r.read<uint8_t>("dtype");
    const auto kind = r.read<uint8_t>("kind");
    const auto rank = r.read<uint8_t>("rank");
    r.read_reserved("padding", 1);
    if (!r.ok()) break;
    if (rank > kMaxRank) {
      r.fail(cat("rank ", unsigned{rank}, " exceeds the maximum ", kMaxRank));
      break;
    }
    t.dtype = static_cast<DType>(dtype);
    t.kind = static_cast<TensorKind>(kind);
    t.shape.rank = rank;
    for (int d = 0; d < t.shape.rank; ++d) t.shape[d] = r.read<int64_t>("dims");
    const auto offset = r.read<uint64_t>("data offset");
    const auto size = r.read<uint64_t>("data size");
    if (!r.ok()) break;
    uint64_t nbytes = 0;
    SYNET_RETURN_IF_ERROR(check_tensor_fields(t, i, &nbytes));
    const std::string label = tensor_label(i, t.name);
    if (t.kind == TensorKind::kConstant) {
      if (size != nbytes)
        return InvalidModel(cat(label, ": data size is ", size, " bytes, but shape ", t.shape.to_string(), " of ",
                                dtype_name(t.dtype), " needs exactly ", nbytes));
      if (offset % df::kAlignment != 0)
        return InvalidModel(cat(label, ": data offset ", offset, " is not a multiple of ", df::kAlignment));
      if (offset < data.offset || offset > data.end() || size > data.end() - offset)
        return InvalidModel(cat(label, ": data [offset ", offset, ", ", size, " bytes) is outside the data section [",
                                data.offset, ", ", data.end(), ")"));
      t.data = file.data() + offset;
    } else if (offset != 0 || size != 0) {
      return InvalidModel(cat(label, ": a non-constant tensor has data [offset ", offset, ", ", size,
                              " bytes); both must be 0"));
    }
    g->tensors.push_back(std::move(t));
  }
  r.expect_consumed();
  return r.status();
}

void read_indices(SectionReader& r, const char* count_field, const char* field, std::vector<int32_t>* out) {
  const uint32_t n = r.read_count(count_field, sizeof(int32_t));
  out->reserve(n);
  for (uint32_t k = 0; k < n && r.ok(); ++k) out->push_back(r.read<int32_t>(field));
}

void read_attribute(SectionReader& r, Attribute* a) {
  a->name = r.read_string("attribute name");
  const auto type = r.read<uint8_t>("attribute type");
  r.read_reserved("attribute padding", 3);
  if (!r.ok()) return;
  a->type = static_cast<AttrType>(type);
  switch (a->type) {
    case AttrType::kInt: a->i = r.read<int64_t>("int attribute"); return;
    case AttrType::kFloat: a->f = r.read_f32("float attribute"); return;
    case AttrType::kString: a->s = r.read_string("string attribute"); return;
    case AttrType::kInts: {
      const uint32_t n = r.read_count("ints attribute count", sizeof(int64_t));
      a->ints.reserve(n);
      for (uint32_t k = 0; k < n && r.ok(); ++k) a->ints.push_back(r.read<int64_t>("ints attribute"));
      return;
    }
    case AttrType::kFloats: {
      const uint32_t n = r.read_count("floats attribute count", sizeof(float));
      a->floats.reserve(n);
      for (uint32_t k = 0; k < n && r.ok(); ++k) a->floats.push_back(r.read_f32("floats attribute"));
      return;
    }
  }
  r.fail(cat("attribute '", a->name, "' has type ", unsigned{type}, ", which is not a known attribute type (valid 1..5)"));
}

Status parse_nodes(std::span<const std::byte> file, const Header& h, Graph* g) {
  SectionReader r(file, h.section(df::Section::kNodes), "nodes");
  const uint32_t count = r.read_count("node count", df::kMinNodeBytes);
  g->nodes.reserve(count);
  for (uint32_t i = 0; i < count && r.ok(); ++i) {
    r.set_record("node", i);
    Node n;
    n.name = r.read_string("name");
    r.set_record_name(n.name);
    n.op = static_cast<OpType>(r.read<uint16_t>("op type"));
    r.read_reserved("padding", 2);
    read_indices(r, "input count", "input", &n.inputs);
    read_indices(r, "output count", "output", &n.outputs);
    const uint32_t nattrs = r.read_count("attribute count", df::kMinAttrBytes);
    n.attrs.reserve(nattrs);
    for (uint32_t k = 0; k < nattrs && r.ok(); ++k) {
      n.attrs.emplace_back();
      read_attribute(r, &n.attrs.back());
    }
    g->nodes.push_back(std::move(n));
  }
  r.expect_consumed();
  return r.status();
}

Status parse_graph_io(std::span<const std::byte> file, const Header& h, Graph* g) {
  SectionReader r(file, h.section(df::Section::kGraphIO), "graph io");
  read_indices(r, "graph input count", "graph input", &g->inputs);
  read_indices(r, "graph output count", "graph output", &g->outputs);
  r.expect_consumed();
  return r.status();
}

Status parse_metadata(std::span<const std::byte> file, const Header& h, Graph* g) {
  SectionReader r(file, h.section(df::Section::kMetadata), "metadata");
  const uint32_t count = r.read_count("entry count", df::kMinMetadataBytes);
  g->metadata.reserve(count);
  for (uint32_t i = 0; i < count && r.ok(); ++i) {
    r.set_record("entry", i);
    std::string key = r.read_string("key");
    r.set_record_name(key);
    std::string value = r.read_string("value");
    g->metadata.emplace_back(std::move(key), std::move(value));
  }
  r.expect_consumed();
  return r.status();
}

}  // namespace

Expected<Graph> parse_deploy_file(std::span<const std::byte> file, const ParseOptions& opt) {
  const auto addr = reinterpret_cast<uintptr_t>(file.data());
  if (opt.require_aligned_buffer && addr % df::kAlignment != 0)
    return InvalidArgument(cat("deploy file buffer at address 0x", std::hex, addr, std::dec, " is not ", df::kAlignment,
                               "-byte aligned; weights are used in place, so load it with mmap or into an aligned "
                               "allocation"));
  SYNET_ASSIGN_OR_RETURN(const Header h, parse_header(file, opt));
  Graph g;
  SYNET_RETURN_IF_ERROR(parse_tensors(file, h, &g));
  SYNET_RETURN_IF_ERROR(parse_nodes(file, h, &g));
  SYNET_RETURN_IF_ERROR(parse_graph_io(file, h, &g));
  SYNET_RETURN_IF_ERROR(parse_metadata(file, h, &g));
  SYNET_RETURN_IF_ERROR(validate_graph_structure(g));
  return g;
}

Status validate_graph_structure(const Graph& g) {
  const size_t nt = g.tensors.size();
  if (nt > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
    return InvalidModel(cat("graph has ", nt, " tensors; tensor indices are 32-bit, so at most 2^31-1 are allowed"));
  if (g.nodes.size() > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
    return InvalidModel(cat("graph has ", g.nodes.size(), " nodes; at most 2^31-1 are allowed"));
  const auto in_range = [nt](int32_t idx) { return idx >= 0 && static_cast<size_t>(idx) < nt; };

  std::unordered_set<std::string_view> names;
  names.reserve(nt);
  for (size_t i = 0; i < nt; ++i) {
    const TensorInfo& t = g.tensors[i];
    uint64_t nbytes = 0;
    SYNET_RETURN_IF_ERROR(check_tensor_fields(t, i, &nbytes));
    if (t.name.empty()) return InvalidModel(cat("tensor ", i, " has an empty name; tensors are bound by name"));
    if (!names.insert(t.name).second)
      return InvalidModel(cat(tensor_label(i, t.name), ": name is already used by tensor ", g.find_tensor(t.name)));
    if (t.is_constant() && t.data == nullptr)
      return InvalidModel(cat(tensor_label(i, t.name), ": constant has no data"));
  }

  // producer[t]: -2 constant, -3 graph input, -1 not yet produced, else the node index.
  constexpr int32_t kNotProduced = -1, kIsConstant = -2, kIsGraphInput = -3;
  std::vector<int32_t> producer(nt, kNotProduced);
  for (size_t i = 0; i < nt; ++i)
    if (g.tensors[i].is_constant()) producer[i] = kIsConstant;

  for (size_t k = 0; k < g.inputs.size(); ++k) {
    const int32_t idx = g.inputs[k];
    if (!in_range(idx))
      return InvalidModel(cat("graph input ", k, " refers to tensor ", idx, ", but there are ", nt, " tensors"));
    const TensorInfo& t = g.tensors[static_cast<size_t>(idx)];
    if (t.kind != TensorKind::kInput)
      return InvalidModel(cat("graph input ", k, " refers to ", tensor_label(static_cast<size_t>(idx), t.name),
                              ", which is ", t.is_constant() ? "a constant" : "an intermediate tensor",
                              "; graph inputs must have kind input"));
    if (producer[static_cast<size_t>(idx)] == kIsGraphInput)
      return InvalidModel(cat("graph input ", k, ": ", tensor_label(static_cast<size_t>(idx), t.name),
                              " is listed as a graph input more than once"));
    producer[static_cast<size_t>(idx)] = kIsGraphInput;
  }
  for (size_t i = 0; i < nt; ++i)
    if (g.tensors[i].kind == TensorKind::kInput && producer[i] != kIsGraphInput)
      return InvalidModel(cat(tensor_label(i, g.tensors[i].name), " has kind input but is not in the graph's input list"));

  // Sets, not pairwise scans: a hostile file may hold 10^5 attributes or outputs.
  std::unordered_set<std::string_view> attr_names;
  for (size_t ni = 0; ni < g.nodes.size(); ++ni) {
    const Node& n = g.nodes[ni];
    const auto op = static_cast<uint16_t>(n.op);
    if (op == 0 || op >= static_cast<uint16_t>(OpType::kCount))
      return InvalidModel(cat("node ", ni, " '", n.name, "': op type ", op, " is not known to this runtime (valid 1..",
                              static_cast<uint16_t>(OpType::kCount) - 1, "); the file may need a newer runtime"));
    for (size_t k = 0; k < n.inputs.size(); ++k) {
      const int32_t idx = n.inputs[k];
      if (idx == -1) continue;  // absent optional input
      if (!in_range(idx))
        return InvalidModel(cat(node_label(ni, n), ": input ", k, " refers to tensor ", idx, ", but there are ", nt,
                                " tensors"));
      if (producer[static_cast<size_t>(idx)] == kNotProduced)
        return InvalidModel(cat(node_label(ni, n), ": input ", k, " uses ",
                                tensor_label(static_cast<size_t>(idx), g.tensors[static_cast<size_t>(idx)].name),
                                " before any node produces it (nodes must be in topological order; a cycle or a "
                                "missing producer also causes this)"));
    }
    if (n.outputs.empty()) return InvalidModel(cat(node_label(ni, n), ": has no outputs"));
    for (size_t k = 0; k < n.outputs.size(); ++k) {
      const int32_t idx = n.outputs[k];
      if (!in_range(idx))
        return InvalidModel(cat(node_label(ni, n), ": output ", k, " refers to tensor ", idx, ", but there are ", nt,
                                " tensors", idx == -1 ? " (-1 is allowed for optional inputs only)" : ""));
      const auto u = static_cast<size_t>(idx);
      const TensorInfo& t = g.tensors[u];
      const int32_t prev = producer[u];
      if (prev == kIsConstant || prev == kIsGraphInput)
        return InvalidModel(cat(node_label(ni, n), ": output ", k, " writes ", tensor_label(u, t.name), ", which is ",
                                prev == kIsConstant ? "a constant" : "a graph input"));
      if (prev >= 0)
        return InvalidModel(cat(node_label(ni, n), ": output ", k, " writes ", tensor_label(u, t.name),
                                ", which is already produced by ", node_label(static_cast<size_t>(prev),
                                                                              g.nodes[static_cast<size_t>(prev)])));
      producer[u] = static_cast<int32_t>(ni);
    }
    attr_names.clear();
    for (const Attribute& attr : n.attrs) {
      const auto type = static_cast<uint8_t>(attr.type);
      if (type < static_cast<uint8_t>(AttrType::kInt) || type > static_cast<uint8_t>(AttrType::kFloats))
        return InvalidModel(cat(node_label(ni, n), ": attribute '", attr.name, "' has unknown type ", unsigned{type}));
      if (!attr_names.insert(attr.name).second)
        return InvalidModel(cat(node_label(ni, n), ": attribute '", attr.name, "' appears more than once"));
    }
  }
  for (size_t i = 0; i < nt; ++i)
    if (producer[i] == kNotProduced)
      return InvalidModel(cat(tensor_label(i, g.tensors[i].name),
                              " is neither a constant nor a graph input, and no node produces it"));

  if (g.outputs.empty()) return InvalidModel("graph has no outputs");
  std::vector<bool> is_output(nt, false);
  for (size_t k = 0; k < g.outputs.size(); ++k) {
    const int32_t idx = g.outputs[k];
    if (!in_range(idx))
      return InvalidModel(cat("graph output ", k, " refers to tensor ", idx, ", but there are ", nt, " tensors"));
    if (is_output[static_cast<size_t>(idx)])
      return InvalidModel(cat("graph output ", k, ": ", tensor_label(static_cast<size_t>(idx),
                                                                        g.tensors[static_cast<size_t>(idx)].name),
                                " is listed as a graph output more than once"));
    is_output[static_cast<size_t>(idx)] = true;
  }
  std::unordered_set<std::string_view> keys;
  keys.reserve(g.metadata.size());
  for (size_t k = 0; k < g.metadata.size(); ++k)
    if (!keys.insert(g.metadata[k].first).second)
      return InvalidModel(cat("metadata entry ", k, ": key '", g.metadata[k].first, "' appears more than once"));
  return {};
}

}  // namespace synet
