// The layout walked here is OpenVDB's file format as OpenVDB 10 reads it (io/Archive, GridDescriptor,
// MetaMap, math/Transform, tree/RootNode, InternalNode, LeafNode, io/Compression): file format
// versions 222 (per-grid compression) to OPENVDB_FILE_VERSION. Every read is checked against what is
// left of the file, or of the grid's own byte range, before it is made.
#include "scene/vdb_check.h"

#pragma GCC visibility push(default)
#include <openvdb/openvdb.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/GridDescriptor.h>
#pragma GCC visibility pop
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <map>
#include <mutex>
#include <cstdint>
#include <cstdio>
#include <set>
#include <sstream>
#include <tuple>
#include <vector>
#include <unistd.h>
#include "core/error.h"
#include "core/quote.h"

namespace vrc::scene_detail {
namespace {

using Tree = openvdb::FloatTree;
using Root = Tree::RootNodeType;
using Upper = Root::ChildNodeType;   // 32^3 children
using Lower = Upper::ChildNodeType;  // 16^3 children
using Leaf = Lower::ChildNodeType;   // 8^3 voxels

constexpr uint32_t kMinVersion = openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION;
constexpr uint32_t kMaxNameBytes = 4096;  // a grid or metadata name
constexpr uint32_t kMaxTypeBytes = 256;   // a grid, metadata or map type name
// Node origins beyond this many voxels from the origin are refused: index extents stay far inside int.
constexpr int32_t kMaxCoord = 1 << 28;
constexpr uint32_t kZip = 0x1, kActiveMask = 0x2, kBlosc = 0x4;

std::string num(uint64_t v) { return std::to_string(v); }

// Sequential reads from [pos, end) of the file through a read-ahead window, each checked against the
// bytes left before it is made.
class Cursor {
 public:
  Cursor(int fd, uint64_t size, const std::string& label) : fd_(fd), size_(size), end_(size), label_(label) {}

  uint64_t pos() const { return pos_; }
  uint64_t left() const { return end_ - pos_; }
  // Reads from here on stay within [pos, end).
  void window(uint64_t pos, uint64_t end) {
    pos_ = pos;
    end_ = end;
  }

  [[noreturn]] void bad(const std::string& what) const {
    fail(VRC_ERROR_IO, label_ + ": not a readable OpenVDB file: " + what + " (at byte " + num(pos_) + " of " +
                           num(size_) + ")");
  }

  void need(uint64_t n, const char* what) const {
    if (n > left())
      bad(std::string(what) + " needs " + num(n) + " bytes, " + num(left()) + " are left" +
          (end_ == size_ ? " (the file is truncated or corrupt)" : " in the grid"));
  }

  // A count of records of at least `bytes` each that cannot fit in what is left.
  void check_count(uint64_t count, uint64_t bytes, const char* what) const {
    if (count > left() / bytes)
      bad(std::string(what) + " of " + num(count) + ", more than the " + num(left()) + " bytes left can hold" +
          (end_ == size_ ? " (the file is truncated or corrupt)" : ""));
  }

  void skip(uint64_t n, const char* what) {
    need(n, what);
    pos_ += n;
  }

  void read(void* dst, uint64_t n, const char* what) {
    need(n, what);
    auto* out = static_cast<char*>(dst);
    while (n > 0) {
      if (pos_ < buf_pos_ || pos_ >= buf_pos_ + buf_.size()) fill();
      const uint64_t k = std::min<uint64_t>(n, buf_pos_ + buf_.size() - pos_);
      std::memcpy(out, buf_.data() + (pos_ - buf_pos_), k);
      out += k;
      pos_ += k;
      n -= k;
    }
  }

  template <class T>
  T get(const char* what) {
    T v{};
    read(&v, sizeof v, what);
    return v;
  }

  std::string string(const char* what, uint32_t max_bytes) {
    const uint32_t n = get<uint32_t>(what);
    if (n > max_bytes) bad(std::string(what) + " of " + num(n) + " bytes, more than the " + num(max_bytes) + " it may have");
    std::string s(n, '\0');
    read(s.data(), n, what);
    return s;
  }

 private:
  void fill() {
    const uint64_t n = std::min<uint64_t>(1 << 16, size_ - pos_);
    buf_.resize(n);
    uint64_t got = 0;
    while (got < n) {
      const ssize_t r = ::pread(fd_, buf_.data() + got, n - got, off_t(pos_ + got));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) bad(r < 0 ? std::string("cannot read: ") + std::strerror(errno) : "the file shrank while it was read");
      got += uint64_t(r);
    }
    buf_pos_ = pos_;
  }

  int fd_;
  uint64_t size_, pos_ = 0, end_;
  std::string label_;
  std::vector<char> buf_;
  uint64_t buf_pos_ = 0;
};

// MetaMap::readMeta: a count, then name, type name and a byte count with the value. Fixed-size
// types read exactly their size whatever the count says, so the count must be it; a string is its
// count of bytes; types OpenVDB does not know (the delayed-load table among them, see
// density_grid.cpp) are skipped by their count.
void check_metadata(Cursor& c) {
  static std::mutex mutex;
  static std::map<std::string, uint32_t> fixed_size;  // registered fixed-size types
  const uint32_t count = c.get<uint32_t>("the metadata count");
  c.check_count(count, 12, "a metadata count");
  for (uint32_t i = 0; i < count; ++i) {
    c.string("a metadata name", kMaxNameBytes);
    const std::string type = c.string("a metadata type name", kMaxTypeBytes);
    const uint32_t bytes = c.get<uint32_t>("a metadata size");
    if (type != "string" && openvdb::Metadata::isRegisteredType(type)) {
      uint32_t expected = 0;
      {
        std::lock_guard<std::mutex> lock(mutex);
        auto it = fixed_size.find(type);
        if (it == fixed_size.end()) it = fixed_size.emplace(type, openvdb::Metadata::createMetadata(type)->size()).first;
        expected = it->second;
      }
      if (bytes != expected)
        c.bad("metadata of type " + squote(type) + " with " + num(bytes) + " bytes instead of " + num(expected));
    }
    c.skip(bytes, "a metadata value");
  }
}

// readCompressedValues of a node of `n` values whose value mask has `active` bits on.
void check_values(Cursor& c, uint32_t compression, bool half, uint32_t n, uint32_t active) {
  const int8_t meta = c.get<int8_t>("a node's compression flag");
  if (meta < 0 || meta > 6) c.bad("a node's compression flag " + std::to_string(int(meta)) + " (0 to 6)");
  if (meta == 2 || meta == 4 || meta == 5) c.skip(sizeof(float), "an inactive value");
  if (meta == 5) c.skip(sizeof(float), "an inactive value");
  if (meta == 3 || meta == 4 || meta == 5) c.skip(n / 8, "a selection mask");
  const uint64_t count = (compression & kActiveMask) && meta != 6 ? active : n;
  const uint64_t bytes = count * (half ? 2 : 4);
  if (half && count == 0) return;
  if (compression & (kBlosc | kZip)) {
    const int64_t stored = c.get<int64_t>("a compressed block's size");
    if (stored <= 0) {
      // A negative size stores the values uncompressed.
      const uint64_t raw = stored == INT64_MIN ? 0 : uint64_t(-stored);
      if (stored == INT64_MIN || raw != bytes)
        c.bad("an uncompressed block of " + num(raw) + " bytes instead of " + num(bytes));
      c.skip(bytes, "a block of values");
    } else {
      // Decompressed here too: OpenVDB throws on a corrupt block from inside a node it has just
      // allocated and leaks the node, so it must only meet blocks that decompress to their size.
      c.need(uint64_t(stored), "a compressed block of values");
      // Blosc adds 16 bytes to incompressible data, zlib a few per 16 KiB.
      if (uint64_t(stored) > bytes + 1024)
        c.bad("a compressed block of " + num(uint64_t(stored)) + " bytes for " + num(bytes) + " bytes of values");
      std::string block(sizeof stored + size_t(stored), '\0');
      std::memcpy(block.data(), &stored, sizeof stored);
      c.read(block.data() + sizeof stored, uint64_t(stored), "a compressed block of values");
      std::istringstream in(block);
      std::vector<char> values(size_t(std::max<uint64_t>(bytes, 1)));
      try {
        if (compression & kBlosc)
          openvdb::io::bloscFromStream(in, values.data(), size_t(bytes));
        else
          openvdb::io::unzipFromStream(in, values.data(), size_t(bytes));
      } catch (const std::exception&) {
        c.bad(std::string(compression & kBlosc ? "a blosc" : "a zip") + " block that does not decompress to its " +
              num(bytes) + " bytes");
      }
    }
  } else {
    c.skip(bytes, "a block of values");
  }
}

uint32_t popcount(const std::vector<uint64_t>& words) {
  uint32_t n = 0;
  for (uint64_t w : words) n += uint32_t(__builtin_popcountll(w));
  return n;
}

struct TreeWalk {
  Cursor& c;
  uint32_t compression;
  bool half;
  VdbGridLayout& out;
  std::vector<uint16_t> leaf_active;  // each leaf's active voxels, in the order its buffer comes

  std::vector<uint64_t> mask(uint32_t bits, const char* what) {
    std::vector<uint64_t> w(bits / 64);
    c.read(w.data(), bits / 8, what);
    return w;
  }

  // InternalNode::readTopology of a node of 2^(3 log2) values whose children are `depth` - 1 deep.
  void internal(int log2, int depth) {
    const uint32_t n = 1u << (3 * log2);
    const std::vector<uint64_t> children = mask(n, "a node's child mask");
    const std::vector<uint64_t> values = mask(n, "a node's value mask");
    check_values(c, compression, half, n, popcount(values));
    ++(log2 == 5 ? out.upper_nodes : out.lower_nodes);
    for (uint32_t i = 0; i < n; ++i) {
      if (!(children[i / 64] >> (i % 64) & 1)) continue;
      if (depth == 1) {
        const std::vector<uint64_t> leaf = mask(512, "a leaf's value mask");
        leaf_active.push_back(uint16_t(popcount(leaf)));
      } else {
        internal(4, depth - 1);
      }
    }
  }

  void topology() {
    if (c.get<int32_t>("the tree's buffer count") != 1) c.bad("a tree with other than one buffer");
    c.skip(sizeof(float), "the background value");
    const uint32_t tiles = c.get<uint32_t>("the root's tile count");
    const uint32_t children = c.get<uint32_t>("the root's child count");
    c.check_count(tiles, 17, "a root tile count");
    c.check_count(children, 12 + 2 * 4096, "a root child count");
    // Keys must be node origins, each once: RootNode keys its table by them.
    std::set<std::tuple<int32_t, int32_t, int32_t>> keys;
    auto key = [&](const char* what) {
      int32_t v[3];
      c.read(v, sizeof v, what);
      for (int32_t x : v)
        if (x % 4096 != 0 || x < -kMaxCoord || x > kMaxCoord)
          c.bad(std::string(what) + " (" + std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " +
                std::to_string(v[2]) + ") that is not a multiple of 4096 within 2^28 voxels of the origin");
      if (!keys.emplace(v[0], v[1], v[2]).second) c.bad(std::string(what) + " that repeats another");
      return std::make_tuple(v[0], v[1], v[2]);
    };
    for (uint32_t t = 0; t < tiles; ++t) {
      key("a root tile's origin");
      c.skip(sizeof(float), "a root tile's value");
      if (c.get<uint8_t>("a root tile's active flag") > 1) c.bad("a root tile's active flag other than 0 or 1");
    }
    out.root_tiles = tiles;
    std::tuple<int32_t, int32_t, int32_t> last{};
    for (uint32_t i = 0; i < children; ++i) {
      const auto k = key("a root child's origin");
      // The buffers follow the root's table order (sorted origins): a file in another order would
      // pair each leaf with another leaf's buffer.
      if (i > 0 && !(last < k)) c.bad("root children out of order");
      last = k;
      internal(5, 2);
    }
  }

  void buffers() {
    for (uint16_t active : leaf_active) {
      uint64_t w[8];
      c.read(w, sizeof w, "a leaf's value mask");
      uint32_t on = 0;
      for (uint64_t x : w) on += uint32_t(__builtin_popcountll(x));
      // OpenVDB counts the values by one of the two masks (the topology's when it reads a file, the
      // buffer's from a stream): they must agree.
      if (on != active) c.bad("a leaf whose buffer mask differs from its topology");
      check_values(c, compression, half, 512, active);
    }
  }
};

}  // namespace

VdbGridLayout check_vdb_file(int fd, uint64_t size, const std::string& path, const std::string& grid_name) {
  const std::string file = squote(path);
  Cursor c(fd, size, file);

  // Archive::readHeader.
  if (c.get<int64_t>("the magic number") != openvdb::OPENVDB_MAGIC) c.bad("no OpenVDB magic number");
  const uint32_t version = c.get<uint32_t>("the format version");
  if (version < kMinVersion || version > openvdb::OPENVDB_FILE_VERSION)
    c.bad("format version " + num(version) + ", outside the " + num(kMinVersion) + " to " +
          num(openvdb::OPENVDB_FILE_VERSION) + " vrc reads");
  c.skip(8, "the library version");
  if (c.get<uint8_t>("the grid-offsets flag") != 1)
    c.bad("a stream without grid offsets (vrc reads .vdb files written by openvdb::io::File)");
  char uuid[36];
  c.read(uuid, sizeof uuid, "the UUID");
  for (int i = 0; i < 36; ++i) {
    const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
    if (dash ? uuid[i] != '-' : !std::isxdigit(static_cast<unsigned char>(uuid[i]))) c.bad("a malformed UUID");
  }
  check_metadata(c);

  // File::readGridDescriptors: each descriptor, then its grid, to the grid's end.
  const int32_t count = c.get<int32_t>("the grid count");
  if (count < 0) c.bad("a grid count of " + std::to_string(count));
  c.check_count(uint64_t(count), 36, "a grid count");
  struct Descriptor {
    std::string unique, name, type, value_type;
    bool half, instance;
    int64_t grid_pos, block_pos, end_pos;
  };
  std::vector<Descriptor> grids;
  for (int32_t i = 0; i < count; ++i) {
    Descriptor d;
    d.unique = c.string("a grid name", kMaxNameBytes);
    d.name = openvdb::io::GridDescriptor::stripSuffix(d.unique);
    d.type = c.string("a grid type", kMaxTypeBytes);
    const std::string half_suffix = "_HalfFloat";  // GridDescriptor.cc's suffix of half-float grids
    d.half = d.type.size() > half_suffix.size() && d.type.compare(d.type.size() - half_suffix.size(), half_suffix.size(), half_suffix) == 0;
    if (d.half) d.type.resize(d.type.size() - half_suffix.size());
    if (!openvdb::GridBase::isRegistered(d.type)) c.bad("grid type " + squote(d.type) + ", which OpenVDB does not know");
    d.value_type = openvdb::GridBase::createGrid(d.type)->valueType();
    d.instance = !c.string("an instance parent name", kMaxNameBytes).empty();
    d.grid_pos = c.get<int64_t>("a grid offset");
    d.block_pos = c.get<int64_t>("a grid offset");
    d.end_pos = c.get<int64_t>("a grid offset");
    const int64_t here = int64_t(c.pos()), n = int64_t(size);
    if (!(here <= d.grid_pos && d.grid_pos <= d.end_pos && d.end_pos <= n &&
          (d.instance || (d.grid_pos <= d.block_pos && d.block_pos <= d.end_pos))))
      c.bad("grid " + squote(d.name) + "'s offsets " + std::to_string(d.grid_pos) + ", " + std::to_string(d.block_pos) +
            ", " + std::to_string(d.end_pos) + " do not lie in order within the file" +
            (d.end_pos > n ? " (the file is truncated or corrupt)" : ""));
    c.window(uint64_t(d.end_pos), size);
    grids.push_back(std::move(d));
  }

  const Descriptor* chosen = nullptr;
  for (const Descriptor& d : grids) {
    const bool match = grid_name.empty() ? d.value_type == "float" && !d.instance : d.unique == grid_name;
    if (match) {
      chosen = &d;
      break;
    }
  }
  if (!chosen && !grid_name.empty())
    for (const Descriptor& d : grids)
      if (d.name == grid_name) {
        chosen = &d;
        break;
      }
  if (!chosen && grid_name.empty())
    fail(VRC_ERROR_INVALID_ARGUMENT, file + ": holds no float grid (a density must be a float grid)");
  if (!chosen) fail(VRC_ERROR_INVALID_ARGUMENT, file + ": has no grid named " + squote(grid_name));
  const std::string label = file + ", grid " + squote(chosen->name);
  if (chosen->value_type != "float")
    fail(VRC_ERROR_INVALID_ARGUMENT, label + ": is a " + chosen->value_type + " grid; a density must be a float grid");
  if (chosen->instance)
    fail(VRC_ERROR_INVALID_ARGUMENT, label + ": is an instance sharing another grid's tree; vrc reads grids with their own");
  if (chosen->type != Tree::treeType())
    fail(VRC_ERROR_INVALID_ARGUMENT, label + ": is a float grid of tree type " + squote(chosen->type) + "; vrc reads " +
                                         Tree::treeType());

  VdbGridLayout out;
  out.name = chosen->unique;
  out.value_type = chosen->value_type;
  out.half = chosen->half;

  // Archive::readGrid: compression, metadata, transform (in [grid, block)), topology, buffers.
  c.window(uint64_t(chosen->grid_pos), uint64_t(chosen->block_pos));
  const uint32_t compression = c.get<uint32_t>("the grid's compression flags");
  if (compression & ~(kZip | kActiveMask | kBlosc)) c.bad("unknown compression flags " + num(compression));
  check_metadata(c);
  const std::string map = c.string("the transform's map type", kMaxTypeBytes);
  static const std::map<std::string, uint32_t> affine_maps = {
      {"AffineMap", 128}, {"UnitaryMap", 128}, {"ScaleMap", 120}, {"UniformScaleMap", 120},
      {"TranslationMap", 24}, {"ScaleTranslateMap", 144}, {"UniformScaleTranslateMap", 144}};
  auto m = affine_maps.find(map);
  if (m == affine_maps.end()) {
    if (!openvdb::math::MapRegistry::isRegistered(map)) c.bad("transform map type " + squote(map) + ", which OpenVDB does not know");
    fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the grid's transform is not affine (frustum or other non-linear maps "
                                             "are not supported)");
  }
  c.skip(m->second, "the transform");
  TreeWalk walk{c, compression, chosen->half, out, {}};
  walk.topology();
  if (c.pos() != uint64_t(chosen->block_pos))
    c.bad("the topology ends before the grid's voxel buffers begin (byte " + std::to_string(chosen->block_pos) + ")");
  c.window(uint64_t(chosen->block_pos), uint64_t(chosen->end_pos));
  walk.buffers();
  out.leaves = walk.leaf_active.size();

  // What the tree takes: its nodes (a leaf's voxels are a separate allocation) and the root's table.
  out.tree_bytes = out.leaves * (sizeof(Leaf) + Leaf::SIZE * sizeof(float)) + out.lower_nodes * sizeof(Lower) +
                   out.upper_nodes * sizeof(Upper) + out.root_tiles * 64;
  if (out.tree_bytes > kMaxGridTreeBytes) {
    char text[160];
    std::snprintf(text, sizeof text, "its tree would take %.2f GiB of memory (%llu leaves, %llu nodes), more than the %llu GiB a grid may",
                  double(out.tree_bytes) / double(1ull << 30), (unsigned long long)out.leaves,
                  (unsigned long long)(out.lower_nodes + out.upper_nodes), (unsigned long long)(kMaxGridTreeBytes >> 30));
    fail(VRC_ERROR_INVALID_ARGUMENT, label + ": " + text);
  }
  return out;
}

}  // namespace vrc::scene_detail
