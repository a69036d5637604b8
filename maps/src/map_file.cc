#include "capsule/maps/map_file.h"

#include "capsule/formats/output_file.h"

#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <sys/stat.h>
#include <vector>

namespace capsule::maps {
namespace {

constexpr int kTreeDepth = 16;       // OctoMap's fixed tree depth
constexpr int kKeyOffset = 32768;    // key of global voxel index 0
const char kBtFirstLine[] = "# Octomap OcTree binary file";
const char kOtFirstLine[] = "# Octomap OcTree file";

[[noreturn]] void Fail(const std::string& origin, const std::string& what) {
  throw MapFileError("map file '" + origin + "': " + what);
}

struct Header {
  std::string id;
  std::size_t size = 0;
  double res = 0;
  std::size_t data_offset = 0;  // first byte of the node stream
};

// Parses the text header after the first line, as OctoMap does: tokens `id`, `size`,
// `res`, lines starting with '#' are comments, `data` and the rest of its line end it.
Header ParseHeader(const std::string& bytes, std::size_t pos, const std::string& origin) {
  Header h;
  bool have_id = false, have_size = false, have_res = false;
  auto next_token = [&](std::string& token) {
    while (pos < bytes.size()) {
      const char c = bytes[pos];
      if (c == '#') {  // comment to end of line
        while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++pos;
      } else {
        break;
      }
    }
    const std::size_t start = pos;
    while (pos < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
    token = bytes.substr(start, pos - start);
    return !token.empty();
  };
  std::string token;
  while (true) {
    if (pos > 4096) Fail(origin, "header longer than 4096 bytes (no 'data' line): corrupt file");
    if (!next_token(token)) Fail(origin, "truncated header: no 'data' line before the end of the file");
    if (token == "data") {
      while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
      if (pos >= bytes.size()) Fail(origin, "truncated: the file ends after the 'data' line, no tree data");
      h.data_offset = pos + 1;
      break;
    }
    std::string value;
    if (!next_token(value)) Fail(origin, "truncated header: '" + token + "' has no value");
    if (token == "id") {
      h.id = value;
      have_id = true;
    } else if (token == "size") {
      char* end = nullptr;
      const unsigned long long n = std::strtoull(value.c_str(), &end, 10);
      if (*end != '\0' || value[0] == '-') Fail(origin, "header 'size " + value + "' is not a node count");
      h.size = static_cast<std::size_t>(n);
      have_size = true;
    } else if (token == "res") {
      char* end = nullptr;
      h.res = std::strtod(value.c_str(), &end);
      if (*end != '\0' || !std::isfinite(h.res) || h.res < 1e-4 || h.res > 100) {
        Fail(origin, "header 'res " + value + "' is not a resolution in [0.0001, 100] m");
      }
      have_res = true;
    } else {
      Fail(origin, "unknown header keyword '" + token.substr(0, 40) + "' (corrupt header)");
    }
  }
  if (!have_id) Fail(origin, "header has no 'id' line (tree type)");
  if (!have_size) Fail(origin, "header has no 'size' line (node count)");
  if (!have_res) Fail(origin, "header has no 'res' line (resolution)");
  return h;
}

// Walks the .bt node stream (2 bytes a node: 2 bits a child, bit pairs LSB first:
// 10 free leaf, 01 occupied leaf, 11 inner node, 00 no child). Returns the node count.
std::size_t WalkBtNodes(const std::string& bytes, std::size_t& pos, const std::string& origin) {
  struct Frame { int depth; };
  std::vector<Frame> stack{{0}};
  std::size_t nodes = 1;  // the root
  while (!stack.empty()) {
    const int depth = stack.back().depth;
    stack.pop_back();
    if (pos + 2 > bytes.size()) {
      Fail(origin, "truncated: tree data ends inside node " + std::to_string(nodes) +
                       " (byte " + std::to_string(pos) + " of " + std::to_string(bytes.size()) + ")");
    }
    const unsigned bits = static_cast<unsigned char>(bytes[pos]) |
                          (static_cast<unsigned>(static_cast<unsigned char>(bytes[pos + 1])) << 8);
    pos += 2;
    int inner = 0;
    for (int c = 0; c < 8; ++c) {
      const unsigned code = (bits >> (2 * c)) & 3u;
      if (code == 0) continue;
      ++nodes;
      if (code == 3) {
        if (depth + 1 >= kTreeDepth) {
          Fail(origin, "corrupt tree data: an inner node below the maximum depth " +
                           std::to_string(kTreeDepth) + " (byte " + std::to_string(pos - 2) + ")");
        }
        ++inner;
      }
    }
    // Depth first, as OctoMap reads; siblings carry the same depth, so their order on
    // the stack does not change what is checked.
    for (int k = 0; k < inner; ++k) stack.push_back({depth + 1});
  }
  return nodes;
}

// Walks the .ot node stream: each node is its data (float log-odds [+ 3 colour bytes])
// followed by one byte of child-existence bits.
std::size_t WalkOtNodes(const std::string& bytes, std::size_t& pos, std::size_t data_bytes,
                        const std::string& origin) {
  std::vector<int> stack{0};
  std::size_t nodes = 0;
  while (!stack.empty()) {
    const int depth = stack.back();
    stack.pop_back();
    ++nodes;
    if (pos + data_bytes + 1 > bytes.size()) {
      Fail(origin, "truncated: tree data ends inside node " + std::to_string(nodes) +
                       " (byte " + std::to_string(pos) + " of " + std::to_string(bytes.size()) + ")");
    }
    float log_odds;
    std::memcpy(&log_odds, bytes.data() + pos, sizeof(float));
    if (!std::isfinite(log_odds)) {
      Fail(origin, "corrupt tree data: node " + std::to_string(nodes) + " has a non-finite log-odds");
    }
    pos += data_bytes;
    const unsigned children = static_cast<unsigned char>(bytes[pos]);
    pos += 1;
    if (children != 0 && depth >= kTreeDepth) {
      Fail(origin, "corrupt tree data: a node below the maximum depth " + std::to_string(kTreeDepth) +
                       " (byte " + std::to_string(pos - 1) + ")");
    }
    for (int c = 0; c < 8; ++c) {
      if (children & (1u << c)) stack.push_back(depth + 1);
    }
  }
  return nodes;
}

// Expands `tree` into the dense grid and counts its leaves.
template <class Tree>
LoadedMap Expand(const Tree& tree, MapInfo info, std::size_t max_voxels) {
  const double res = tree.getResolution();
  std::array<long, 3> lo{std::numeric_limits<long>::max(), std::numeric_limits<long>::max(),
                         std::numeric_limits<long>::max()};
  std::array<long, 3> hi{std::numeric_limits<long>::min(), std::numeric_limits<long>::min(),
                         std::numeric_limits<long>::min()};
  double occupied_voxels = 0, free_voxels = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const long cells = 1L << (kTreeDepth - static_cast<int>(it.getDepth()));
    const octomap::OcTreeKey key = it.getIndexKey();
    const double voxel_count = static_cast<double>(cells) * cells * cells;  // exact below 2^53
    if (tree.isNodeOccupied(*it)) {
      ++info.occupied_leaves;
      occupied_voxels += voxel_count;
    } else {
      ++info.free_leaves;
      free_voxels += voxel_count;
    }
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], static_cast<long>(key[a]) - kKeyOffset);
      hi[a] = std::max(hi[a], static_cast<long>(key[a]) - kKeyOffset + cells);
    }
  }
  if (info.occupied_leaves + info.free_leaves == 0) {
    Fail(info.origin, "the tree holds no known voxel (empty map)");
  }
  if (info.occupied_leaves == 0) {
    Fail(info.origin, "the map has no occupied voxel, so no ground to roll on");
  }
  std::array<int, 3> min_index{}, size{};
  double voxels = 1;
  for (int a = 0; a < 3; ++a) {
    min_index[a] = static_cast<int>(lo[a]);
    size[a] = static_cast<int>(hi[a] - lo[a]);
    voxels *= size[a];
  }
  if (voxels > static_cast<double>(max_voxels)) {
    Fail(info.origin, "known space spans " + std::to_string(size[0]) + " x " + std::to_string(size[1]) +
                          " x " + std::to_string(size[2]) + " voxels, more than the dense grid limit of " +
                          std::to_string(max_voxels) + " voxels");
  }
  LoadedMap out{info, VoxelGrid(res, min_index, size)};
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const int cells = 1 << (kTreeDepth - static_cast<int>(it.getDepth()));
    const octomap::OcTreeKey key = it.getIndexKey();
    std::array<int, 3> a0{}, a1{};
    for (int a = 0; a < 3; ++a) {
      a0[a] = static_cast<int>(key[a]) - kKeyOffset - min_index[a];
      a1[a] = a0[a] + cells;
    }
    out.grid.FillBox(a0, a1, tree.isNodeOccupied(*it) ? Voxel::kOccupied : Voxel::kFree);
  }
  const double voxel_volume = res * res * res;
  out.info.occupied_volume_m3 = occupied_voxels * voxel_volume;
  out.info.free_volume_m3 = free_voxels * voxel_volume;
  out.info.unknown_volume_m3 = std::max(0.0, voxels - occupied_voxels - free_voxels) * voxel_volume;
  out.info.min_m = out.grid.min_m();
  out.info.max_m = out.grid.max_m();
  out.info.grid_size = size;
  return out;
}

// Silences std::cerr while OctoMap reads (it reports each tree it reads there); the
// caller's own messages are errors we throw.
class QuietCerr {
 public:
  QuietCerr() : saved_(std::cerr.rdbuf(nullptr)) {}
  ~QuietCerr() { std::cerr.rdbuf(saved_); }
  QuietCerr(const QuietCerr&) = delete;
  QuietCerr& operator=(const QuietCerr&) = delete;

 private:
  std::streambuf* saved_;
};

// An OcTree that can be built node by node from the top (for WriteMapBt).
class TreeBuilder : public octomap::OcTree {
 public:
  explicit TreeBuilder(double res) : octomap::OcTree(res) {}
  octomap::OcTreeNode* CreateRoot() {
    root = new octomap::OcTreeNode();
    tree_size = 1;
    size_changed = true;
    return root;
  }
};

// Bottom-up merge of the grid into uniform octree blocks.
class BlockMerger {
 public:
  static constexpr std::uint8_t kMixed = 3;
  struct Node {
    std::array<std::uint8_t, 8> state;  // Voxel value of a uniform child, or kMixed
    std::array<std::int32_t, 8> child;  // index of a mixed child's Node
  };
  struct Result {
    std::uint8_t state;
    std::int32_t node;
  };

  explicit BlockMerger(const VoxelGrid& grid) : grid_(grid) {
    for (int a = 0; a < 3; ++a) {
      lo_[a] = grid.min_index()[a] + kKeyOffset;
      hi_[a] = lo_[a] + grid.size()[a];
      if (lo_[a] < 0 || hi_[a] > (1 << kTreeDepth)) {
        throw MapFileError("map grid lies outside OctoMap's key range at this resolution");
      }
    }
  }

  // Block of 2^level voxels a side with lower-corner key k.
  Result Build(std::array<int, 3> k, int level) {
    const int n = 1 << level;
    for (int a = 0; a < 3; ++a) {
      if (k[a] >= hi_[a] || k[a] + n <= lo_[a]) return {static_cast<std::uint8_t>(Voxel::kUnknown), -1};
    }
    if (level == 0) return {static_cast<std::uint8_t>(StateAt(k)), -1};
    const int half = n / 2;
    Node node;
    bool uniform = true;
    for (int c = 0; c < 8; ++c) {
      const std::array<int, 3> kc{k[0] + ((c & 1) ? half : 0), k[1] + ((c & 2) ? half : 0),
                                  k[2] + ((c & 4) ? half : 0)};
      Result r = level == 1 ? Result{static_cast<std::uint8_t>(StateAt(kc)), -1} : Build(kc, level - 1);
      node.state[c] = r.state;
      node.child[c] = r.node;
      if (r.state == kMixed || r.state != node.state[0]) uniform = false;
    }
    if (uniform) return {node.state[0], -1};
    nodes_.push_back(node);
    return {kMixed, static_cast<std::int32_t>(nodes_.size() - 1)};
  }

  const std::vector<Node>& nodes() const { return nodes_; }

 private:
  Voxel StateAt(const std::array<int, 3>& k) const {
    const int i = k[0] - lo_[0], j = k[1] - lo_[1], kk = k[2] - lo_[2];
    return grid_.StateOrUnknown(i, j, kk);
  }

  const VoxelGrid& grid_;
  std::array<int, 3> lo_{}, hi_{};
  std::vector<Node> nodes_;
};

void Attach(TreeBuilder& tree, octomap::OcTreeNode* node, const BlockMerger& merger, std::int32_t index) {
  const BlockMerger::Node& n = merger.nodes()[index];
  for (unsigned c = 0; c < 8; ++c) {
    if (n.state[c] == static_cast<std::uint8_t>(Voxel::kUnknown)) continue;
    octomap::OcTreeNode* child = tree.createNodeChild(node, c);
    if (n.state[c] == BlockMerger::kMixed) {
      Attach(tree, child, merger, n.child[c]);
      child->setLogOdds(child->getMaxChildLogOdds());
    } else if (n.state[c] == static_cast<std::uint8_t>(Voxel::kOccupied)) {
      child->setLogOdds(tree.getClampingThresMaxLog());
    } else {
      child->setLogOdds(tree.getClampingThresMinLog());
    }
  }
}

}  // namespace

std::string MapInfo::Summary() const {
  std::ostringstream s;
  s << "map " << origin << ": " << tree_type << ", resolution " << resolution_m << " m\n"
    << "  bounds min [" << min_m[0] << ", " << min_m[1] << ", " << min_m[2] << "] m, max [" << max_m[0]
    << ", " << max_m[1] << ", " << max_m[2] << "] m\n"
    << "  grid " << grid_size[0] << " x " << grid_size[1] << " x " << grid_size[2] << " voxels\n"
    << "  nodes " << tree_nodes << ", leaves occupied " << occupied_leaves << ", free " << free_leaves << "\n"
    << "  volume occupied " << occupied_volume_m3 << " m^3, free " << free_volume_m3 << " m^3, unknown "
    << unknown_volume_m3 << " m^3 (inside the bounds)\n";
  return s.str();
}

LoadedMap LoadMapFromBytes(const std::string& bytes, const std::string& origin, std::size_t max_grid_voxels) {
  if (bytes.empty()) Fail(origin, "the file is empty");
  const std::size_t eol = bytes.find('\n');
  std::string first = bytes.substr(0, std::min(eol, std::size_t{200}));
  if (!first.empty() && first.back() == '\r') first.pop_back();
  MapFormat format;
  if (first == kBtFirstLine) {
    format = MapFormat::kBinaryBt;
  } else if (first == kOtFirstLine) {
    format = MapFormat::kFullOt;
  } else {
    Fail(origin, "not an OctoMap file: the first line is neither '" + std::string(kBtFirstLine) +
                     "' (.bt) nor '" + kOtFirstLine + "' (.ot)");
  }
  if (eol == std::string::npos) Fail(origin, "truncated: the file ends in its first line");
  const Header h = ParseHeader(bytes, eol + 1, origin);

  std::size_t pos = h.data_offset;
  std::size_t nodes = 0;
  if (format == MapFormat::kBinaryBt) {
    if (h.id != "OcTree") {
      Fail(origin, "tree type '" + h.id.substr(0, 40) +
                       "' cannot be used: a .bt file must hold an OcTree (ColorOcTree is read from .ot)");
    }
    nodes = WalkBtNodes(bytes, pos, origin);
  } else {
    std::size_t data_bytes = 0;
    if (h.id == "OcTree") {
      data_bytes = sizeof(float);
    } else if (h.id == "ColorOcTree") {
      data_bytes = sizeof(float) + 3;
    } else {
      Fail(origin, "tree type '" + h.id.substr(0, 40) + "' cannot be used (capsule reads OcTree and ColorOcTree)");
    }
    nodes = WalkOtNodes(bytes, pos, data_bytes, origin);
  }
  if (pos != bytes.size()) {
    Fail(origin, "corrupt: " + std::to_string(bytes.size() - pos) + " bytes after the end of the tree data");
  }
  if (nodes != h.size) {
    Fail(origin, "corrupt: the header says " + std::to_string(h.size) + " nodes, the tree data holds " +
                     std::to_string(nodes));
  }

  MapInfo info;
  info.origin = origin;
  info.tree_type = h.id;
  info.resolution_m = h.res;
  info.tree_nodes = nodes;
  std::istringstream in(bytes);
  if (format == MapFormat::kBinaryBt) {
    octomap::OcTree tree(h.res);
    bool ok;
    {
      QuietCerr quiet;
      ok = tree.readBinary(in);
    }
    if (!ok) Fail(origin, "OctoMap could not read the binary tree");
    return Expand(tree, info, max_grid_voxels);
  }
  std::unique_ptr<octomap::AbstractOcTree> tree;
  {
    QuietCerr quiet;
    tree.reset(octomap::AbstractOcTree::read(in));
  }
  if (!tree) Fail(origin, "OctoMap could not read the tree");
  if (const auto* t = dynamic_cast<const octomap::OcTree*>(tree.get())) return Expand(*t, info, max_grid_voxels);
  if (const auto* t = dynamic_cast<const octomap::ColorOcTree*>(tree.get())) return Expand(*t, info, max_grid_voxels);
  Fail(origin, "tree type '" + tree->getTreeType() + "' cannot be used");
}

LoadedMap LoadMap(const std::string& path, std::size_t max_grid_voxels) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) Fail(path, "does not exist");
  if (S_ISDIR(st.st_mode)) Fail(path, "is a directory, not a map file");
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot be opened for reading");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) Fail(path, "read error");
  return LoadMapFromBytes(bytes, path, max_grid_voxels);
}

std::string MapToBtBytes(const VoxelGrid& grid) {
  BlockMerger merger(grid);
  const BlockMerger::Result root = merger.Build({0, 0, 0}, kTreeDepth);
  if (root.state != BlockMerger::kMixed) {
    throw MapFileError("cannot write a map: the grid has no known voxel or fills the whole key space");
  }
  TreeBuilder tree(grid.resolution_m());
  octomap::OcTreeNode* r = tree.CreateRoot();
  Attach(tree, r, merger, root.node);
  r->setLogOdds(r->getMaxChildLogOdds());
  std::ostringstream out;
  if (!tree.writeBinary(out)) throw MapFileError("OctoMap failed to serialise the map");
  return out.str();
}

void WriteMapBt(const VoxelGrid& grid, const std::string& path) {
  formats::WriteFileAtomically(path, MapToBtBytes(grid));
}

}  // namespace capsule::maps
