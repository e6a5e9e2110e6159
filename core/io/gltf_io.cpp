#include "core/io/gltf_io.h"

#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>

#include "core/base/error.h"
#include "core/base/resource_limits.h"
#include "core/io/mtl_io.h"
#include "core/io/obj_io.h"
#include "core/base/resources.h"

namespace cw {

namespace {

constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;

int component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

int component_count(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

// Reads one component, converting normalized integers to [-1,1] / [0,1] as the spec says.
double read_component(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const int8_t v = static_cast<int8_t>(p[0]);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    default: return 0;
  }
}

// Validated, typed access to a model's accessors: every byte range is checked before reading.
class AccessorReader {
 public:
  AccessorReader(const tinygltf::Model& model, const std::string& path) : model_(model), path_(path) {}

  [[noreturn]] void fail(const std::string& problem) const { throw Error(path_, problem); }

  const tinygltf::Accessor& accessor(int index, const std::string& role) const {
    if (index < 0 || index >= static_cast<int>(model_.accessors.size()))
      fail(role + " refers to accessor " + std::to_string(index) + " but the file has " +
           std::to_string(model_.accessors.size()));
    return model_.accessors[static_cast<size_t>(index)];
  }

  // Checks that `count` elements of `element_size` bytes at `offset` with `stride` fit in the bufferView
  // and that the bufferView fits in its buffer; returns a pointer to the first element.
  const unsigned char* view_range(int view_index, size_t offset, size_t count, size_t element_size, size_t stride,
                                  const std::string& what) const {
    if (view_index < 0 || view_index >= static_cast<int>(model_.bufferViews.size()))
      fail(what + " refers to bufferView " + std::to_string(view_index) + " but the file has " +
           std::to_string(model_.bufferViews.size()));
    const tinygltf::BufferView& view = model_.bufferViews[static_cast<size_t>(view_index)];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model_.buffers.size()))
      fail("bufferView " + std::to_string(view_index) + " refers to buffer " + std::to_string(view.buffer) +
           " but the file has " + std::to_string(model_.buffers.size()));
    const tinygltf::Buffer& buffer = model_.buffers[static_cast<size_t>(view.buffer)];
    if (view.byteOffset > buffer.data.size() || view.byteLength > buffer.data.size() - view.byteOffset)
      fail("bufferView " + std::to_string(view_index) + " (offset " + std::to_string(view.byteOffset) + ", length " +
           std::to_string(view.byteLength) + ") exceeds buffer " + std::to_string(view.buffer) + " of " +
           std::to_string(buffer.data.size()) + " bytes (truncated or missing buffer?)");
    const std::string too_small = what + " does not fit in bufferView " + std::to_string(view_index) + " (" +
                                  std::to_string(view.byteLength) + " bytes)";
    if (offset > view.byteLength) fail(too_small);
    if (count > 0) {
      const size_t room = view.byteLength - offset;  // no overflow: every step stays below byteLength
      if (element_size > room || (stride > 0 && count - 1 > (room - element_size) / stride)) fail(too_small);
    }
    return buffer.data.data() + view.byteOffset + offset;
  }

  // All elements of an accessor as doubles (#count x components, row-major), sparse substitution applied.
  std::vector<double> read(int index, const std::string& role, int expected_components) const {
    const tinygltf::Accessor& a = accessor(index, role);
    const std::string what = role + " (accessor " + std::to_string(index) + ")";
    const int nc = component_count(a.type);
    const int cs = component_size(a.componentType);
    if (nc == 0 || cs == 0) fail(what + " has an invalid type or component type");
    if (expected_components > 0 && nc != expected_components)
      fail(what + " has " + std::to_string(nc) + " components, expected " + std::to_string(expected_components));
    const size_t count = a.count;
    // Bounds before any arithmetic or allocation, so absurd counts cannot overflow or exhaust memory.
    if (a.bufferView >= 0) {
      if (a.bufferView >= static_cast<int>(model_.bufferViews.size()))
        fail(what + " refers to bufferView " + std::to_string(a.bufferView) + " but the file has " +
             std::to_string(model_.bufferViews.size()));
      if (count > model_.bufferViews[static_cast<size_t>(a.bufferView)].byteLength)
        fail(what + " has count " + std::to_string(count) + ", more than its bufferView can hold");
    } else if (count > kMaxUnbackedElements) {
      // No bufferView: zeros (plus sparse values), so nothing in the file backs the count.
      fail(what + " has no bufferView and an implausible count " + std::to_string(count) + " (at most " +
           std::to_string(kMaxUnbackedElements) + ")");
    }
    if (a.sparse.isSparse && (a.sparse.count < 0 || static_cast<size_t>(a.sparse.count) > count))
      fail(what + " has a sparse count larger than its count");
    std::vector<double> out(count * static_cast<size_t>(nc), 0.0);
    if (a.bufferView >= 0) {
      const tinygltf::BufferView& view = model_.bufferViews[static_cast<size_t>(a.bufferView)];
      const size_t element = static_cast<size_t>(nc * cs);
      const size_t stride = view.byteStride ? view.byteStride : element;
      if (stride < element) fail(what + " has a byteStride smaller than its element size");
      const unsigned char* base = view_range(a.bufferView, a.byteOffset, count, element, stride, what);
      for (size_t i = 0; i < count; ++i)
        for (int c = 0; c < nc; ++c)
          out[i * nc + c] = read_component(base + i * stride + static_cast<size_t>(c * cs), a.componentType, a.normalized);
    } else if (!a.sparse.isSparse) {
      // No bufferView and not sparse: all zeros per the spec (also what Draco leaves behind).
    }
    if (a.sparse.isSparse) {
      const size_t n = static_cast<size_t>(a.sparse.count);
      const int ics = component_size(a.sparse.indices.componentType);
      if (ics == 0 || a.sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
          a.sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
          a.sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT)
        fail(what + " has sparse indices of an invalid component type");
      const unsigned char* ip = view_range(a.sparse.indices.bufferView, a.sparse.indices.byteOffset, n,
                                           static_cast<size_t>(ics), static_cast<size_t>(ics), what + " sparse indices");
      const size_t element = static_cast<size_t>(nc * cs);
      const unsigned char* vp = view_range(a.sparse.values.bufferView, a.sparse.values.byteOffset, n, element, element,
                                           what + " sparse values");
      for (size_t k = 0; k < n; ++k) {
        const size_t target = static_cast<size_t>(read_component(ip + k * ics, a.sparse.indices.componentType, false));
        if (target >= count) fail(what + " sparse index " + std::to_string(target) + " is out of range");
        for (int c = 0; c < nc; ++c)
          out[target * nc + c] = read_component(vp + k * element + static_cast<size_t>(c * cs), a.componentType, a.normalized);
      }
    }
    for (double x : out)
      if (!std::isfinite(x)) fail(what + " contains NaN or infinite values");
    return out;
  }

  // Index accessor values, each checked against vertex_count.
  std::vector<int> read_indices(int index, const std::string& role, size_t vertex_count) const {
    const tinygltf::Accessor& a = accessor(index, role);
    if (a.type != TINYGLTF_TYPE_SCALAR ||
        (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
         a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
         a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
      fail(role + " (accessor " + std::to_string(index) + ") must be scalar unsigned byte/short/int");
    if (a.normalized) fail(role + " (accessor " + std::to_string(index) + ") must not be normalized");
    std::vector<double> values = read(index, role, 1);
    std::vector<int> out(values.size());
    for (size_t i = 0; i < values.size(); ++i) {
      if (values[i] >= static_cast<double>(vertex_count))
        fail(role + " (accessor " + std::to_string(index) + ") index " + std::to_string(static_cast<long long>(values[i])) +
             " is out of range: the primitive has " + std::to_string(vertex_count) + " vertices");
      out[i] = static_cast<int>(values[i]);
    }
    return out;
  }

 private:
  const tinygltf::Model& model_;
  const std::string& path_;
};

Eigen::Matrix4d local_transform(const tinygltf::Node& node) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) M(r, c) = node.matrix[static_cast<size_t>(c * 4 + r)];  // column-major
    return M;
  }
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3) T.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4)
    T.rotate(Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized());
  if (node.scale.size() == 3) T.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return T.matrix();
}

// Image loader that keeps the encoded bytes (PNG/JPEG/...) untouched, so export re-embeds them exactly.
bool keep_encoded_image(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                        const unsigned char* bytes, int size, void*) {
  image->as_is = true;
  // tinygltf 2.7 hands a bufferView image's bytes over without checking the view against its buffer
  // (found by fuzz_glb: a heap overflow); those are copied after loading, with the bounds checked.
  if (image->bufferView >= 0) return true;
  image->image.assign(bytes, bytes + size);
  return true;
}

// The bytes of images stored in bufferViews (see keep_encoded_image), after checking the view lies inside
// its buffer.
void copy_buffer_view_images(tinygltf::Model& model, const std::string& path) {
  for (size_t i = 0; i < model.images.size(); ++i) {
    tinygltf::Image& image = model.images[i];
    if (image.bufferView < 0) continue;
    if (static_cast<size_t>(image.bufferView) >= model.bufferViews.size())
      throw Error(path, "image " + std::to_string(i) + " names bufferView " + std::to_string(image.bufferView) +
                            ", which does not exist");
    const tinygltf::BufferView& view = model.bufferViews[static_cast<size_t>(image.bufferView)];
    if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= model.buffers.size())
      throw Error(path, "image " + std::to_string(i) + ": its bufferView names a buffer that does not exist");
    const std::vector<unsigned char>& data = model.buffers[static_cast<size_t>(view.buffer)].data;
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset)
      throw Error(path, "image " + std::to_string(i) + ": its bufferView reaches past the end of its buffer");
    const auto begin = data.begin() + static_cast<std::ptrdiff_t>(view.byteOffset);
    image.image.assign(begin, begin + static_cast<std::ptrdiff_t>(view.byteLength));
  }
}

// Images are always embedded through bufferViews, so nothing is ever written beside the output.
bool never_write_image(const std::string*, const std::string*, const tinygltf::Image*, bool, std::string*, void*) {
  return false;
}

std::string sniff_mime(const std::vector<unsigned char>& b, const std::string& fallback) {
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "image/png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
  if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 && std::memcmp(b.data() + 8, "WEBP", 4) == 0)
    return "image/webp";
  return fallback;
}

struct Traversal {
  const tinygltf::Model& model;
  const AccessorReader& reader;
  Mesh& mesh;
  GltfSource& source;
  std::vector<Eigen::Vector3d> V, N;
  std::vector<Eigen::Vector2d> UV;
  std::vector<bool> visited;
  std::set<int> checked_skins;

  void visit(int node_index, const Eigen::Matrix4d& parent) {
    if (node_index < 0 || node_index >= static_cast<int>(model.nodes.size()))
      reader.fail("scene refers to node " + std::to_string(node_index) + " but the file has " +
                  std::to_string(model.nodes.size()));
    if (visited[static_cast<size_t>(node_index)])
      reader.fail("node " + std::to_string(node_index) + " is reached twice (cycle or several parents)");
    visited[static_cast<size_t>(node_index)] = true;
    const tinygltf::Node& node = model.nodes[static_cast<size_t>(node_index)];
    const Eigen::Matrix4d world = parent * local_transform(node);
    if (!world.allFinite()) reader.fail("node " + std::to_string(node_index) + " has a non-finite transform");
    if (node.mesh >= 0) add_mesh(node_index, node.mesh, world);
    for (int child : node.children) visit(child, world);
  }

  void add_mesh(int node_index, int mesh_index, const Eigen::Matrix4d& world) {
    if (mesh_index >= static_cast<int>(model.meshes.size()))
      reader.fail("node " + std::to_string(node_index) + " refers to mesh " + std::to_string(mesh_index) +
                  " but the file has " + std::to_string(model.meshes.size()));
    const tinygltf::Mesh& gm = model.meshes[static_cast<size_t>(mesh_index)];
    const int skin = model.nodes[static_cast<size_t>(node_index)].skin;
    const size_t joint_count = skin >= 0 ? check_skin(node_index, skin) : 0;
    // A skinned mesh is placed by its joints, not by its node: read it in the bind pose, as stored.
    const Eigen::Matrix4d placed = skin >= 0 ? Eigen::Matrix4d::Identity() : world;
    const Eigen::Matrix3d L = placed.topLeftCorner<3, 3>();
    const Eigen::Matrix3d normal_matrix = L.inverse().transpose();
    const bool mirrored = L.determinant() < 0;
    std::map<int, int> block_of_accessor;  // POSITION accessor -> block index for this node
    for (size_t p = 0; p < gm.primitives.size(); ++p) {
      const tinygltf::Primitive& prim = gm.primitives[p];
      const std::string role = "mesh " + std::to_string(mesh_index) + " primitive " + std::to_string(p);
      auto pos_it = prim.attributes.find("POSITION");
      if (pos_it == prim.attributes.end()) continue;  // nothing to deform
      const int pos_accessor = pos_it->second;
      int block_index;
      auto found = block_of_accessor.find(pos_accessor);
      if (found == block_of_accessor.end()) {
        std::vector<double> P = reader.read(pos_accessor, role + " POSITION", 3);
        GltfSource::Block block;
        block.node = node_index;
        block.mesh = mesh_index;
        block.position_accessor = pos_accessor;
        block.first_vertex = static_cast<int>(V.size());
        block.vertex_count = static_cast<int>(P.size() / 3);
        block.world = placed;
        block.skin = skin;
        for (size_t i = 0; i < P.size(); i += 3) {
          const Eigen::Vector4d h(P[i], P[i + 1], P[i + 2], 1.0);
          V.push_back((placed * h).head<3>());
        }
        N.resize(V.size(), Eigen::Vector3d::Zero());
        UV.resize(V.size(), Eigen::Vector2d::Zero());
        block_index = static_cast<int>(source.blocks.size());
        source.blocks.push_back(block);
        block_of_accessor[pos_accessor] = block_index;
      } else {
        block_index = found->second;
      }
      const GltfSource::Block& block = source.blocks[static_cast<size_t>(block_index)];
      const size_t count = static_cast<size_t>(block.vertex_count);
      auto attribute = [&](const char* name, int components) -> std::vector<double> {
        auto it = prim.attributes.find(name);
        if (it == prim.attributes.end()) return {};
        std::vector<double> values = reader.read(it->second, role + " " + name, components);
        if (values.size() != count * static_cast<size_t>(components))
          reader.fail(role + " " + name + " has " + std::to_string(values.size() / components) +
                      " elements but POSITION has " + std::to_string(count));
        return values;
      };
      const std::vector<double> normals = attribute("NORMAL", 3);
      for (size_t i = 0; i < normals.size() / 3; ++i) {
        const Eigen::Vector3d n = normal_matrix * Eigen::Vector3d(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
        N[block.first_vertex + i] = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : n;
      }
      if (skin >= 0)
        for (const auto& [name, accessor] : prim.attributes) {
          if (name.rfind("JOINTS_", 0) != 0) continue;
          const std::vector<double> joints = attribute(name.c_str(), 4);
          for (size_t i = 0; i < joints.size(); ++i)
            if (joints[i] >= static_cast<double>(joint_count))
              reader.fail(role + " " + name + " (accessor " + std::to_string(accessor) + ") vertex " +
                          std::to_string(i / 4) + " uses joint " + std::to_string(static_cast<long long>(joints[i])) +
                          " but skin " + std::to_string(skin) + " has " + std::to_string(joint_count) + " joints");
        }
      const std::vector<double> uvs = attribute("TEXCOORD_0", 2);
      for (size_t i = 0; i < uvs.size() / 2; ++i) UV[block.first_vertex + i] = Eigen::Vector2d(uvs[2 * i], 1.0 - uvs[2 * i + 1]);
      // Triangles of the primitive, in block-local indices.
      std::vector<int> idx;
      if (prim.indices >= 0) {
        idx = reader.read_indices(prim.indices, role + " indices", count);
      } else {
        idx.resize(count);
        for (size_t i = 0; i < count; ++i) idx[i] = static_cast<int>(i);
      }
      auto add_triangle = [&](int a, int b, int c) {
        if (mirrored) std::swap(b, c);
        mesh.F.push_back({block.first_vertex + a, block.first_vertex + b, block.first_vertex + c});
        source.face_material.push_back(prim.material);
      };
      const size_t n = idx.size();
      if (prim.mode == TINYGLTF_MODE_TRIANGLES || prim.mode == -1) {
        if (n % 3 != 0) reader.fail(role + " has " + std::to_string(n) + " triangle indices, not a multiple of 3");
        for (size_t t = 0; t + 2 < n; t += 3) add_triangle(idx[t], idx[t + 1], idx[t + 2]);
      } else if (prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        for (size_t t = 0; t + 2 < n; ++t) {
          int a = idx[t], b = idx[t + 1], c = idx[t + 2];
          if (a == b || b == c || a == c) continue;  // strips use degenerate triangles as joints
          if (t % 2) std::swap(a, b);
          add_triangle(a, b, c);
        }
      } else if (prim.mode == TINYGLTF_MODE_TRIANGLE_FAN) {
        for (size_t t = 1; t + 1 < n; ++t) add_triangle(idx[0], idx[t], idx[t + 1]);
      } else if (prim.mode < 0 || prim.mode > 6) {
        reader.fail(role + " has an invalid mode " + std::to_string(prim.mode));
      }
      // Points and lines: vertices only.
    }
  }

  // Checks skin `skin` of node `node_index` once; returns its joint count.
  size_t check_skin(int node_index, int skin) {
    const std::string role = "skin " + std::to_string(skin);
    if (skin >= static_cast<int>(model.skins.size()))
      reader.fail("node " + std::to_string(node_index) + " refers to " + role + " but the file has " +
                  std::to_string(model.skins.size()) + " skins");
    const tinygltf::Skin& s = model.skins[static_cast<size_t>(skin)];
    if (!checked_skins.insert(skin).second) return s.joints.size();
    if (s.joints.empty()) reader.fail(role + " has no joints");
    const auto nodes = static_cast<int>(model.nodes.size());
    for (size_t k = 0; k < s.joints.size(); ++k)
      if (s.joints[k] < 0 || s.joints[k] >= nodes)
        reader.fail(role + " joint " + std::to_string(k) + " refers to node " + std::to_string(s.joints[k]) +
                    ", which does not exist (the file has " + std::to_string(nodes) + " nodes)");
    if (s.skeleton >= nodes)
      reader.fail(role + " skeleton refers to node " + std::to_string(s.skeleton) + ", which does not exist (the file has " +
                  std::to_string(nodes) + " nodes)");
    if (s.inverseBindMatrices >= 0 &&
        reader.read(s.inverseBindMatrices, role + " inverseBindMatrices", 16).size() < 16 * s.joints.size())
      reader.fail(role + " inverseBindMatrices (accessor " + std::to_string(s.inverseBindMatrices) + ") has fewer than " +
                  std::to_string(s.joints.size()) + " matrices, one per joint");
    return s.joints.size();
  }
};

// Every node holding a mesh gets its own copy of the mesh's vertices, so a small file can instance one
// accessor many times: refuse, before reading any, when all nodes together declare too many (an upper
// bound of what the traversal reads; bad indices are left to it).
void check_declared_vertices(const tinygltf::Model& model, const std::string& path) {
  size_t total = 0, unbacked = 0;
  for (const tinygltf::Node& node : model.nodes) {
    if (node.mesh < 0 || node.mesh >= static_cast<int>(model.meshes.size())) continue;
    std::set<int> positions;
    for (const tinygltf::Primitive& prim : model.meshes[static_cast<size_t>(node.mesh)].primitives) {
      const auto it = prim.attributes.find("POSITION");
      if (it == prim.attributes.end() || it->second < 0 || it->second >= static_cast<int>(model.accessors.size()) ||
          !positions.insert(it->second).second)
        continue;
      const tinygltf::Accessor& a = model.accessors[static_cast<size_t>(it->second)];
      if (a.bufferView >= static_cast<int>(model.bufferViews.size()) ||
          (a.bufferView >= 0 && a.count > model.bufferViews[static_cast<size_t>(a.bufferView)].byteLength))
        continue;  // a count its bufferView cannot hold: the reader names that problem
      const size_t count = std::min(a.count, kMaxMeshVertices + 1);
      total += count;
      if (a.bufferView < 0) unbacked += count;
      if (total > kMaxMeshVertices)
        throw Error(path, "the nodes declare more than " + std::to_string(kMaxMeshVertices) +
                              " vertices in all (each node instancing a mesh gets its own copy)");
      if (unbacked > kMaxUnbackedElements)
        throw Error(path, "the nodes declare more than " + std::to_string(kMaxUnbackedElements) +
                              " vertices without data (POSITION accessors with no bufferView)");
    }
  }
}

void check_supported(const tinygltf::Model& model, const std::string& path) {
  for (const std::string& ext : model.extensionsRequired)
    if (ext == "KHR_draco_mesh_compression" || ext == "EXT_meshopt_compression" || ext == "KHR_meshopt_compression")
      throw Error(path, "uses " + ext + ", which cagewarp cannot decode (export the file uncompressed)");
}

}  // namespace

Mesh parse_gltf(const std::string& bytes, const std::string& path, const std::string& base_dir) {
  auto model = std::make_shared<tinygltf::Model>();
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keep_encoded_image, nullptr);
  std::string err, warn;
  bool ok;
  if (bytes.size() > 0xFFFFFFF0u) throw Error(path, "file is too large for glTF (over 4 GiB)");
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  if (binary) {
    ok = loader.LoadBinaryFromMemory(model.get(), &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                     static_cast<unsigned int>(bytes.size()), base_dir);
  } else {
    if (bytes.empty()) throw Error(path, "file is empty");
    ok = loader.LoadASCIIFromString(model.get(), &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()),
                                    base_dir);
  }
  if (!ok) {
    // tinygltf's messages can span lines; keep the first one so the CLI prints a single line.
    std::string first = err.substr(0, err.find('\n'));
    while (!first.empty() && (first.back() == '\r' || first.back() == ' ')) first.pop_back();
    throw Error(path, std::string("invalid ") + (binary ? "GLB" : "glTF") + " file: " +
                          (first.empty() ? "parse failed" : first));
  }
  copy_buffer_view_images(*model, path);
  check_supported(*model, path);
  check_declared_vertices(*model, path);

  AccessorReader reader(*model, path);
  Mesh mesh;
  mesh.path = path;
  auto source = std::make_shared<GltfSource>();
  Traversal walk{*model, reader, mesh, *source, {}, {}, {}, std::vector<bool>(model->nodes.size(), false), {}};
  std::vector<int> roots;
  if (model->defaultScene >= 0 && model->defaultScene < static_cast<int>(model->scenes.size())) {
    roots = model->scenes[static_cast<size_t>(model->defaultScene)].nodes;
  } else if (!model->scenes.empty()) {
    roots = model->scenes[0].nodes;
  } else {
    std::vector<bool> is_child(model->nodes.size(), false);
    for (const auto& node : model->nodes)
      for (int c : node.children)
        if (c >= 0 && c < static_cast<int>(is_child.size())) is_child[static_cast<size_t>(c)] = true;
    for (size_t i = 0; i < model->nodes.size(); ++i)
      if (!is_child[i]) roots.push_back(static_cast<int>(i));
  }
  for (int r : roots) walk.visit(r, Eigen::Matrix4d::Identity());
  if (walk.V.empty()) throw Error(path, "mesh is empty: the scene has no mesh primitive with POSITION");

  const Eigen::Index nv = static_cast<Eigen::Index>(walk.V.size());
  mesh.V.resize(nv, 3);
  for (Eigen::Index i = 0; i < nv; ++i) mesh.V.row(i) = walk.V[static_cast<size_t>(i)].transpose();
  // UVs / normals exist when any primitive had them (others are zero): same indexing as F.
  bool any_uv = false, any_n = false;
  for (size_t p = 0; p < model->meshes.size(); ++p)
    for (const auto& prim : model->meshes[p].primitives) {
      any_uv |= prim.attributes.count("TEXCOORD_0") > 0;
      any_n |= prim.attributes.count("NORMAL") > 0;
    }
  if (any_uv) {
    mesh.UV.resize(nv, 2);
    for (Eigen::Index i = 0; i < nv; ++i) mesh.UV.row(i) = walk.UV[static_cast<size_t>(i)].transpose();
    mesh.FUV = mesh.F;
  }
  if (any_n) {
    mesh.N.resize(nv, 3);
    for (Eigen::Index i = 0; i < nv; ++i) mesh.N.row(i) = walk.N[static_cast<size_t>(i)].transpose();
    mesh.FN = mesh.F;
  }
  source->model = model;
  mesh.gltf = source;
  return mesh;
}

Mesh read_gltf(const std::string& path) {
  const std::string bytes = read_file_bytes(path);
  std::string base_dir = std::filesystem::path(path).parent_path().string();
  return parse_gltf(bytes, path, base_dir.empty() ? "." : base_dir);
}

int append_buffer_view(tinygltf::Model& model, const void* data, size_t size, int target) {
  if (model.buffers.empty()) model.buffers.emplace_back();
  std::vector<unsigned char>& buf = model.buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buf.size();
  view.byteLength = size;
  view.target = target;
  const auto* bytes = static_cast<const unsigned char*>(data);
  buf.insert(buf.end(), bytes, bytes + size);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size() - 1);
}

int add_default_material(tinygltf::Model& model) {
  tinygltf::Material material;
  material.name = "default";
  material.pbrMetallicRoughness.baseColorFactor = {0.8, 0.8, 0.8, 1.0};
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 0.6;
  model.materials.push_back(material);
  return static_cast<int>(model.materials.size() - 1);
}

std::shared_ptr<const GltfSource> material_source(const std::vector<MtlMaterial>& materials,
                                                  std::vector<int> face_material, std::vector<std::string> warnings) {
  auto model = std::make_shared<tinygltf::Model>();
  model->asset.version = "2.0";
  std::map<std::string, int> texture_of;  // texture file -> texture index
  for (const MtlMaterial& m : materials) {
    PbrMaterial pbr = mtl_to_pbr(m);
    int texture = -1;
    if (pbr.textured) {
      auto found = texture_of.find(m.map_Kd);
      if (found != texture_of.end()) {
        texture = found->second;
      } else {
        tinygltf::Image image;
        image.image = m.texture;
        image.mimeType = sniff_mime(image.image, "");
        image.name = std::filesystem::path(m.map_Kd).filename().string();
        if (image.mimeType == "image/png" || image.mimeType == "image/jpeg") {
          model->images.push_back(std::move(image));
          tinygltf::Texture t;
          t.source = static_cast<int>(model->images.size() - 1);
          model->textures.push_back(t);
          texture = static_cast<int>(model->textures.size() - 1);
        } else {
          warnings.push_back(m.map_Kd + ": texture of material '" + m.name +
                             "' is neither PNG nor JPEG, which glTF needs; exported untextured");
        }
        texture_of[m.map_Kd] = texture;
      }
      if (texture < 0) {
        MtlMaterial untextured = m;
        untextured.texture.clear();
        pbr = mtl_to_pbr(untextured);
      }
    }
    tinygltf::Material g;
    g.name = m.name;
    g.pbrMetallicRoughness.baseColorFactor = {pbr.base_color[0], pbr.base_color[1], pbr.base_color[2], pbr.base_color[3]};
    g.pbrMetallicRoughness.metallicFactor = pbr.metallic;
    g.pbrMetallicRoughness.roughnessFactor = pbr.roughness;
    g.pbrMetallicRoughness.baseColorTexture.index = texture;
    if (pbr.base_color[3] < 1.0) g.alphaMode = "BLEND";
    if (pbr.has_specular) {
      tinygltf::Value::Array colour;
      for (int c = 0; c < 3; ++c) colour.emplace_back(pbr.specular_color[c]);
      tinygltf::Value::Object specular;
      specular["specularColorFactor"] = tinygltf::Value(colour);
      g.extensions["KHR_materials_specular"] = tinygltf::Value(specular);
      if (model->extensionsUsed.empty()) model->extensionsUsed.push_back("KHR_materials_specular");
    }
    model->materials.push_back(std::move(g));
  }
  auto source = std::make_shared<GltfSource>();
  source->model = model;
  source->face_material = std::move(face_material);
  source->warnings = std::move(warnings);
  return source;
}

namespace {


int append_accessor(tinygltf::Model& model, const std::vector<float>& values, int type, int components,
                    int target, bool with_bounds) {
  tinygltf::Accessor a;
  a.bufferView = append_buffer_view(model, values.data(), values.size() * sizeof(float), target);
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.type = type;
  a.count = values.size() / static_cast<size_t>(components);
  if (with_bounds && a.count > 0) {
    a.minValues.assign(static_cast<size_t>(components), std::numeric_limits<double>::infinity());
    a.maxValues.assign(static_cast<size_t>(components), -std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < a.count; ++i)
      for (int c = 0; c < components; ++c) {
        const double v = values[i * components + c];
        a.minValues[c] = std::min(a.minValues[c], v);
        a.maxValues[c] = std::max(a.maxValues[c], v);
      }
  }
  model.accessors.push_back(a);
  return static_cast<int>(model.accessors.size() - 1);
}

// Overwrites a plain FLOAT accessor's elements in place (respecting byteStride); false when the
// accessor cannot be written in place (sparse, not float, no bufferView).
bool overwrite_accessor(tinygltf::Model& model, int index, const std::vector<float>& values, int components,
                        bool with_bounds) {
  tinygltf::Accessor& a = model.accessors[static_cast<size_t>(index)];
  if (a.sparse.isSparse || a.bufferView < 0 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT ||
      component_count(a.type) != components || a.count * static_cast<size_t>(components) != values.size())
    return false;
  tinygltf::BufferView& view = model.bufferViews[static_cast<size_t>(a.bufferView)];
  const size_t element = static_cast<size_t>(components) * 4;
  const size_t stride = view.byteStride ? view.byteStride : element;
  unsigned char* base = model.buffers[static_cast<size_t>(view.buffer)].data.data() + view.byteOffset + a.byteOffset;
  for (size_t i = 0; i < a.count; ++i) std::memcpy(base + i * stride, values.data() + i * components, element);
  if (with_bounds) {
    a.minValues.assign(static_cast<size_t>(components), std::numeric_limits<double>::infinity());
    a.maxValues.assign(static_cast<size_t>(components), -std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < a.count; ++i)
      for (int c = 0; c < components; ++c) {
        a.minValues[c] = std::min<double>(a.minValues[c], values[i * components + c]);
        a.maxValues[c] = std::max<double>(a.maxValues[c], values[i * components + c]);
      }
  }
  return true;
}

// Area-weighted vertex normals where vertices at the same position (glTF seams) share one normal.
Eigen::MatrixXd welded_normals(const Eigen::MatrixXd& V, const Polygons& F, const Eigen::MatrixXd& fallback) {
  const Eigen::MatrixXi T = triangulate(F);
  std::map<std::array<double, 3>, int> group_of;
  std::vector<int> group(static_cast<size_t>(V.rows()));
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    auto [it, inserted] = group_of.emplace(std::array<double, 3>{V(i, 0), V(i, 1), V(i, 2)}, static_cast<int>(group_of.size()));
    group[static_cast<size_t>(i)] = it->second;
  }
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(group_of.size()), 3);
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Eigen::Vector3d a = V.row(T(t, 0)), b = V.row(T(t, 1)), c = V.row(T(t, 2));
    const Eigen::RowVector3d n = (b - a).cross(c - a).transpose();
    for (int k = 0; k < 3; ++k) G.row(group[static_cast<size_t>(T(t, k))]) += n;
  }
  Eigen::MatrixXd N(V.rows(), 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    Eigen::RowVector3d n = G.row(group[static_cast<size_t>(i)]);
    if (n.norm() == 0 && fallback.rows() == V.rows()) n = fallback.row(i);
    N.row(i) = n.norm() > 0 ? Eigen::RowVector3d(n.normalized()) : Eigen::RowVector3d(0, 0, 1);
  }
  return N;
}

// Puts every decoded-as-is image into a bufferView of buffer 0 so the output is self-contained.
void embed_images(tinygltf::Model& model) {
  for (auto& image : model.images) {
    if (image.bufferView >= 0 || image.image.empty()) continue;
    image.mimeType = sniff_mime(image.image, image.mimeType.empty() ? "image/png" : image.mimeType);
    image.bufferView = append_buffer_view(model, image.image.data(), image.image.size(), 0);
    model.bufferViews.back().target = 0;
    image.uri.clear();
  }
}

}  // namespace

std::vector<unsigned char> encoded_image_bytes(const tinygltf::Model& model, int image_index) {
  if (image_index < 0 || image_index >= static_cast<int>(model.images.size())) return {};
  const tinygltf::Image& image = model.images[static_cast<size_t>(image_index)];
  if (!image.image.empty()) return image.image;
  if (image.bufferView < 0 || image.bufferView >= static_cast<int>(model.bufferViews.size())) return {};
  const tinygltf::BufferView& view = model.bufferViews[static_cast<size_t>(image.bufferView)];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size())) return {};
  const auto& data = model.buffers[static_cast<size_t>(view.buffer)].data;
  if (view.byteOffset + view.byteLength > data.size()) return {};
  return std::vector<unsigned char>(data.begin() + static_cast<long>(view.byteOffset),
                                    data.begin() + static_cast<long>(view.byteOffset + view.byteLength));
}

void copy_materials(const tinygltf::Model& source, tinygltf::Model& target) {
  if (!target.materials.empty() || !target.textures.empty() || !target.samplers.empty() || !target.images.empty())
    throw Error("copy_materials: the target model already has materials or textures");
  target.materials = source.materials;
  target.textures = source.textures;
  target.samplers = source.samplers;
  target.images = source.images;
  for (size_t i = 0; i < target.images.size(); ++i) {
    tinygltf::Image& image = target.images[i];
    if (image.image.empty()) image.image = encoded_image_bytes(source, static_cast<int>(i));
    image.bufferView = -1;  // the source's views mean nothing in the target
  }
  embed_images(target);
  for (const auto* list : {&source.extensionsUsed, &source.extensionsRequired}) {
    auto& out = list == &source.extensionsUsed ? target.extensionsUsed : target.extensionsRequired;
    for (const std::string& ext : *list)
      if ((ext.rfind("KHR_materials_", 0) == 0 || ext.rfind("KHR_texture_", 0) == 0 || ext.rfind("EXT_texture_", 0) == 0) &&
          std::find(out.begin(), out.end(), ext) == out.end())
        out.push_back(ext);
  }
}

namespace {

void update_source_model(tinygltf::Model& model, const GltfSource& source, const Mesh& mesh,
                         const GltfWriteOptions& options) {
  int expected = 0;
  for (const auto& b : source.blocks) expected = std::max(expected, b.first_vertex + b.vertex_count);
  if (mesh.V.rows() != expected)
    throw Error(mesh.path, "mesh has " + std::to_string(mesh.V.rows()) + " vertices but its glTF source has " +
                               std::to_string(expected));
  // Buffers become embedded (buffer 0 goes into the GLB BIN chunk, others into data URIs).
  for (auto& buffer : model.buffers) buffer.uri.clear();

  Eigen::MatrixXd world_normals;
  if (options.recompute_normals) world_normals = welded_normals(mesh.V, mesh.F, mesh.N);

  std::set<int> claimed_accessors;
  std::set<int> claimed_meshes;
  std::map<std::pair<int, int>, int> new_position;  // (node, old accessor) -> accessor to use
  std::map<std::pair<int, int>, int> new_normal;
  std::map<int, int> mesh_of_node;
  for (const auto& block : source.blocks) {
    tinygltf::Node& node = model.nodes[static_cast<size_t>(block.node)];
    if (!mesh_of_node.count(block.node)) {
      if (claimed_meshes.count(node.mesh)) {  // another node instances this mesh: give this node its own copy
        model.meshes.push_back(model.meshes[static_cast<size_t>(node.mesh)]);
        node.mesh = static_cast<int>(model.meshes.size() - 1);
      }
      claimed_meshes.insert(node.mesh);
      mesh_of_node[block.node] = node.mesh;
    }
    const Eigen::Matrix4d inverse = block.world.inverse();
    const Eigen::Matrix3d L = block.world.topLeftCorner<3, 3>();
    if (!inverse.allFinite() || std::abs(L.determinant()) < 1e-300)
      throw Error(mesh.path, "node " + std::to_string(block.node) + " has a singular transform; cannot export");
    std::vector<float> local(static_cast<size_t>(block.vertex_count) * 3);
    for (int i = 0; i < block.vertex_count; ++i) {
      const Eigen::Vector4d h(mesh.V(block.first_vertex + i, 0), mesh.V(block.first_vertex + i, 1),
                              mesh.V(block.first_vertex + i, 2), 1.0);
      const Eigen::Vector4d p = inverse * h;
      for (int c = 0; c < 3; ++c) local[static_cast<size_t>(3 * i + c)] = static_cast<float>(p[c]);
    }
    for (float x : local)
      if (!std::isfinite(x)) throw Error(mesh.path, "deformed positions contain NaN or infinite values");
    int pos = block.position_accessor;
    if (claimed_accessors.count(pos) || !overwrite_accessor(model, pos, local, 3, true))
      pos = append_accessor(model, local, TINYGLTF_TYPE_VEC3, 3, kArrayBuffer, true);
    claimed_accessors.insert(block.position_accessor);
    new_position[{block.node, block.position_accessor}] = pos;

    std::vector<float> local_normals;
    if (options.recompute_normals) {
      local_normals.resize(local.size());
      for (int i = 0; i < block.vertex_count; ++i) {
        Eigen::Vector3d n = L.transpose() * world_normals.row(block.first_vertex + i).transpose();
        n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d(0, 0, 1);
        for (int c = 0; c < 3; ++c) local_normals[static_cast<size_t>(3 * i + c)] = static_cast<float>(n[c]);
      }
    }
    for (auto& prim : model.meshes[static_cast<size_t>(node.mesh)].primitives) {
      auto it = prim.attributes.find("POSITION");
      if (it == prim.attributes.end() || it->second != block.position_accessor) continue;
      it->second = pos;
      if (options.recompute_normals) {
        // Source tangents no longer fit the moved surface; without TANGENT, viewers derive them
        // (MikkTSpace, as the glTF spec asks), which is what the source's normal maps expect.
        prim.attributes.erase("TANGENT");
        for (auto& target : prim.targets) target.erase("TANGENT");
      }
      auto nit = prim.attributes.find("NORMAL");
      if (!options.recompute_normals || nit == prim.attributes.end()) continue;
      const std::pair<int, int> key{block.node, nit->second};
      auto done = new_normal.find(key);
      if (done == new_normal.end()) {
        int nacc = nit->second;
        if (claimed_accessors.count(nacc) || !overwrite_accessor(model, nacc, local_normals, 3, false))
          nacc = append_accessor(model, local_normals, TINYGLTF_TYPE_VEC3, 3, kArrayBuffer, false);
        claimed_accessors.insert(nit->second);
        done = new_normal.emplace(key, nacc).first;
      }
      nit->second = done->second;
    }
  }
  int default_material = -1;
  for (auto& gm : model.meshes)
    for (auto& prim : gm.primitives)
      if (prim.material < 0) {
        if (default_material < 0) default_material = add_default_material(model);
        prim.material = default_material;
      }
  embed_images(model);
}

struct CornerKey {
  int v, uv, n;
  bool operator==(const CornerKey& o) const { return v == o.v && uv == o.uv && n == o.n; }
};
struct CornerHash {
  size_t operator()(const CornerKey& k) const {
    return (static_cast<size_t>(k.v) * 73856093u) ^ (static_cast<size_t>(k.uv) * 19349663u) ^
           (static_cast<size_t>(k.n) * 83492791u);
  }
};

tinygltf::Model fresh_model(const Mesh& mesh, const GltfWriteOptions& options) {
  const bool has_uv = mesh.UV.rows() > 0 && mesh.FUV.size() == mesh.F.size();
  const bool keep_normals = !options.recompute_normals && mesh.N.rows() > 0 && mesh.FN.size() == mesh.F.size();
  const Eigen::MatrixXd smooth = keep_normals ? Eigen::MatrixXd() : vertex_normals(mesh.V, triangulate(mesh.F));

  std::vector<float> positions, normals, uvs;
  // Triangles by material: a material-only source's face materials, else every face on -1 (default).
  const GltfSource* materials = mesh.gltf && mesh.gltf->model && mesh.gltf->face_material.size() == mesh.F.size()
                                    ? mesh.gltf.get() : nullptr;
  std::map<int, std::vector<uint32_t>> indices_of;
  std::unordered_map<CornerKey, uint32_t, CornerHash> vertex_of;
  auto emit = [&](int v, int uv, int n) -> uint32_t {
    const CornerKey key{v, has_uv ? uv : -1, keep_normals ? n : -1};
    auto [it, inserted] = vertex_of.emplace(key, static_cast<uint32_t>(positions.size() / 3));
    if (inserted) {
      for (int c = 0; c < 3; ++c) positions.push_back(static_cast<float>(mesh.V(v, c)));
      Eigen::Vector3d normal = keep_normals ? Eigen::Vector3d(mesh.N.row(n).transpose())
                                            : Eigen::Vector3d(smooth.row(v).transpose());
      normal = normal.norm() > 0 ? Eigen::Vector3d(normal.normalized()) : Eigen::Vector3d(0, 0, 1);
      for (int c = 0; c < 3; ++c) normals.push_back(static_cast<float>(normal[c]));
      if (has_uv) {
        uvs.push_back(static_cast<float>(mesh.UV(uv, 0)));
        uvs.push_back(static_cast<float>(1.0 - mesh.UV(uv, 1)));  // glTF's v axis points down
      }
    }
    return it->second;
  };
  for (size_t f = 0; f < mesh.F.size(); ++f) {
    const auto& face = mesh.F[f];
    int material = materials ? materials->face_material[f] : -1;
    if (material >= static_cast<int>(materials ? materials->model->materials.size() : 0)) material = -1;
    std::vector<uint32_t>& indices = indices_of[material];
    for (size_t k = 1; k + 1 < face.size(); ++k)
      for (size_t corner : {size_t{0}, k, k + 1})
        indices.push_back(emit(face[corner], has_uv ? mesh.FUV[f][corner] : -1, keep_normals ? mesh.FN[f][corner] : -1));
  }
  const bool points = mesh.F.empty();
  if (points)
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) emit(static_cast<int>(v), -1, -1);

  for (float x : positions)
    if (!std::isfinite(x)) throw Error(mesh.path, "positions contain NaN or infinite values");

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "cagewarp";
  if (materials) copy_materials(*materials->model, model);
  tinygltf::Primitive prim;
  prim.mode = points ? TINYGLTF_MODE_POINTS : TINYGLTF_MODE_TRIANGLES;
  prim.attributes["POSITION"] = append_accessor(model, positions, TINYGLTF_TYPE_VEC3, 3, kArrayBuffer, true);
  if (!points) prim.attributes["NORMAL"] = append_accessor(model, normals, TINYGLTF_TYPE_VEC3, 3, kArrayBuffer, false);
  if (has_uv && !points) prim.attributes["TEXCOORD_0"] = append_accessor(model, uvs, TINYGLTF_TYPE_VEC2, 2, kArrayBuffer, false);
  if (points) indices_of[-1];  // one primitive, without indices
  int default_material = -1;
  tinygltf::Mesh gm;
  for (const auto& [material, indices] : indices_of) {
    tinygltf::Primitive part = prim;
    if (material >= 0) {
      part.material = material;
    } else {
      if (default_material < 0) default_material = add_default_material(model);
      part.material = default_material;
    }
    if (!points) {
      tinygltf::Accessor a;
      a.bufferView = append_buffer_view(model, indices.data(), indices.size() * sizeof(uint32_t), kElementArrayBuffer);
      a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
      a.type = TINYGLTF_TYPE_SCALAR;
      a.count = indices.size();
      model.accessors.push_back(a);
      part.indices = static_cast<int>(model.accessors.size() - 1);
    }
    gm.primitives.push_back(part);
  }
  gm.name = "mesh";
  model.meshes.push_back(gm);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = "mesh";
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  return model;
}

}  // namespace

std::string format_gltf(const Mesh& mesh, bool binary, const GltfWriteOptions& options) {
  if (mesh.V.rows() == 0) throw Error(mesh.path, "mesh is empty: nothing to export");
  tinygltf::Model model;
  if (mesh.gltf && mesh.gltf->model && !mesh.gltf->blocks.empty()) {
    model = *mesh.gltf->model;
    update_source_model(model, *mesh.gltf, mesh, options);
  } else {
    model = fresh_model(mesh, options);
  }
  if (!model.buffers.empty())
    while (model.buffers[0].data.size() % 4) model.buffers[0].data.push_back(0);
  tinygltf::TinyGLTF writer;
  writer.SetImageWriter(never_write_image, nullptr);
  std::ostringstream out;
  if (!writer.WriteGltfSceneToStream(&model, out, !binary, binary))
    throw Error(mesh.path, "glTF serialisation failed");
  return out.str();
}

void write_gltf(const std::string& path, const Mesh& mesh, const GltfWriteOptions& options) {
  const std::string ext = lower_extension(path);
  if (ext != "gltf" && ext != "glb") throw Error(path, "not a .gltf or .glb file name");
  write_file_atomic(path, format_gltf(mesh, ext == "glb", options));
}

namespace {

// The skins of the source's skinned blocks, in increasing index.
std::vector<int> used_skins(const Mesh& mesh) {
  std::set<int> skins;
  if (mesh.gltf && mesh.gltf->model)
    for (const auto& block : mesh.gltf->blocks)
      if (block.skin >= 0) skins.insert(block.skin);
  return {skins.begin(), skins.end()};
}

// One inverse bind matrix per joint of `skin` (identities when the skin has none).
std::vector<Eigen::Matrix4d> inverse_bind_matrices(const tinygltf::Model& model, int skin, const std::string& path) {
  const tinygltf::Skin& s = model.skins[static_cast<size_t>(skin)];
  std::vector<Eigen::Matrix4d> out(s.joints.size(), Eigen::Matrix4d::Identity());
  if (s.inverseBindMatrices < 0) return out;
  const std::vector<double> m =
      AccessorReader(model, path).read(s.inverseBindMatrices, "skin " + std::to_string(skin) + " inverseBindMatrices", 16);
  for (size_t k = 0; k < out.size() && 16 * k + 15 < m.size(); ++k)
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) out[k](r, c) = m[16 * k + static_cast<size_t>(4 * c + r)];  // column-major
  return out;
}

// Rest global transform of every node (parents from the children lists; unreachable cycles stay local).
std::vector<Eigen::Matrix4d> rest_globals(const tinygltf::Model& model, std::vector<int>& parent) {
  const size_t n = model.nodes.size();
  parent.assign(n, -1);
  for (size_t i = 0; i < n; ++i)
    for (int c : model.nodes[i].children)
      if (c >= 0 && static_cast<size_t>(c) < n) parent[static_cast<size_t>(c)] = static_cast<int>(i);
  std::vector<Eigen::Matrix4d> global(n);
  for (size_t i = 0; i < n; ++i) {
    Eigen::Matrix4d g = local_transform(model.nodes[i]);
    int p = parent[i];
    for (size_t depth = 0; p >= 0 && depth < n; ++depth, p = parent[static_cast<size_t>(p)])
      g = local_transform(model.nodes[static_cast<size_t>(p)]) * g;
    global[i] = g;
  }
  return global;
}

// Adds `delta` to node `node`'s local translation (TRS or matrix).
void translate_local(tinygltf::Node& node, const Eigen::Vector3d& delta) {
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 3; ++c) node.matrix[static_cast<size_t>(12 + c)] += delta[c];
    return;
  }
  node.translation.resize(3, 0.0);
  for (int c = 0; c < 3; ++c) node.translation[static_cast<size_t>(c)] += delta[c];
}

// Adds each moved node's local offset to the keys of the animation channels on its translation.
void offset_translation_channels(tinygltf::Model& model, const std::map<int, Eigen::Vector3d>& local_offset,
                                 const std::string& path) {
  for (size_t a = 0; a < model.animations.size(); ++a) {
    tinygltf::Animation& anim = model.animations[a];
    for (size_t ch = 0; ch < anim.channels.size(); ++ch) {
      tinygltf::AnimationChannel& channel = anim.channels[ch];
      auto moved = local_offset.find(channel.target_node);
      if (channel.target_path != "translation" || moved == local_offset.end()) continue;
      if (channel.sampler < 0 || channel.sampler >= static_cast<int>(anim.samplers.size()))
        throw Error(path, "animation " + std::to_string(a) + " channel refers to sampler " +
                              std::to_string(channel.sampler) + ", which does not exist");
      tinygltf::AnimationSampler sampler = anim.samplers[static_cast<size_t>(channel.sampler)];
      const std::vector<double> keys =
          AccessorReader(model, path).read(sampler.output, "animation " + std::to_string(a) + " output", 3);
      const bool cubic = sampler.interpolation == "CUBICSPLINE";
      std::vector<float> values(keys.size());
      for (size_t i = 0; i < keys.size(); ++i)
        values[i] = static_cast<float>(keys[i] + ((!cubic || (i / 3) % 3 == 1) ? moved->second[i % 3] : 0.0));
      sampler.output = append_accessor(model, values, TINYGLTF_TYPE_VEC3, 3, 0, false);
      int users = 0;
      for (const auto& other : anim.channels) users += other.sampler == channel.sampler;
      if (users == 1) {
        anim.samplers[static_cast<size_t>(channel.sampler)] = sampler;
      } else {  // the sampler also drives other channels: this one gets its own
        anim.samplers.push_back(sampler);
        channel.sampler = static_cast<int>(anim.samplers.size() - 1);
      }
    }
  }
}

}  // namespace

Eigen::MatrixXd skin_joint_positions(const Mesh& mesh) {
  std::vector<Eigen::Vector3d> rows;
  for (int skin : used_skins(mesh))
    for (const Eigen::Matrix4d& ibm : inverse_bind_matrices(*mesh.gltf->model, skin, mesh.path))
      rows.push_back(ibm.inverse().block<3, 1>(0, 3));
  Eigen::MatrixXd P(static_cast<Eigen::Index>(rows.size()), 3);
  for (size_t i = 0; i < rows.size(); ++i) P.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  return P;
}

void move_skin_joints(Mesh& mesh, const Eigen::MatrixXd& moved) {
  const std::vector<int> skins = used_skins(mesh);
  if (skins.empty()) throw Error(mesh.path, "the mesh has no skinned primitive: no joints to move");
  const Eigen::Index joint_count = skin_joint_positions(mesh).rows();
  if (moved.rows() != joint_count || moved.cols() != 3 || !moved.allFinite())
    throw Error(mesh.path, "moved joint positions do not match the skins' " + std::to_string(joint_count) +
                               " joints (or are not finite)");
  auto model = std::make_shared<tinygltf::Model>(*mesh.gltf->model);
  std::vector<int> parent;
  const std::vector<Eigen::Matrix4d> global = rest_globals(*model, parent);
  std::map<int, Eigen::Vector3d> world_offset;  // joint node -> translation of its global rest transform
  Eigen::Index row = 0;
  for (int skin : skins) {
    const std::vector<Eigen::Matrix4d> ibm = inverse_bind_matrices(*model, skin, mesh.path);
    tinygltf::Skin& s = model->skins[static_cast<size_t>(skin)];
    std::vector<float> values;
    for (size_t k = 0; k < s.joints.size(); ++k, ++row) {
      const Eigen::Matrix4d bind = ibm[k].inverse();
      const Eigen::Vector3d d = moved.row(row).transpose() - bind.block<3, 1>(0, 3);
      Eigen::Matrix4d moved_bind = bind;
      moved_bind.block<3, 1>(0, 3) += d;
      Eigen::Matrix4d inverse = moved_bind.inverse();
      inverse.row(3) << 0, 0, 0, 1;  // exactly affine, as the validator checks
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) values.push_back(static_cast<float>(inverse(r, c)));
      const int node = s.joints[k];
      if (!world_offset.count(node))
        world_offset[node] = (global[static_cast<size_t>(node)] * ibm[k]).topLeftCorner<3, 3>() * d;
    }
    s.inverseBindMatrices = append_accessor(*model, values, TINYGLTF_TYPE_MAT4, 16, 0, false);
  }
  // Local translations, parents before children: each node's global moves by its own offset (joints)
  // or its parent's (everything else), so a joint's local change is its offset less its parent's.
  const size_t n = model->nodes.size();
  std::vector<Eigen::Vector3d> offset(n, Eigen::Vector3d::Zero());
  std::vector<int> order;  // roots first, then children after their parent
  for (size_t i = 0; i < n; ++i)
    if (parent[i] < 0) order.push_back(static_cast<int>(i));
  for (size_t k = 0; k < order.size() && order.size() <= n; ++k)
    for (int c : model->nodes[static_cast<size_t>(order[k])].children)
      if (c >= 0 && static_cast<size_t>(c) < n && parent[static_cast<size_t>(c)] == order[k]) order.push_back(c);
  std::map<int, Eigen::Vector3d> local_offset;
  for (int i : order) {
    const Eigen::Vector3d inherited = parent[static_cast<size_t>(i)] >= 0 ? offset[static_cast<size_t>(parent[static_cast<size_t>(i)])]
                                                                          : Eigen::Vector3d::Zero();
    auto own = world_offset.find(i);
    offset[static_cast<size_t>(i)] = own == world_offset.end() ? inherited : own->second;
    if (own == world_offset.end() || own->second == inherited) continue;
    const Eigen::Matrix3d P = parent[static_cast<size_t>(i)] >= 0
                                  ? Eigen::Matrix3d(global[static_cast<size_t>(parent[static_cast<size_t>(i)])].topLeftCorner<3, 3>())
                                  : Eigen::Matrix3d::Identity();
    const Eigen::Vector3d delta = P.inverse() * (own->second - inherited);
    translate_local(model->nodes[static_cast<size_t>(i)], delta);
    local_offset[i] = delta;
  }
  offset_translation_channels(*model, local_offset, mesh.path);
  auto source = std::make_shared<GltfSource>(*mesh.gltf);
  source->model = model;
  mesh.gltf = source;
}

}  // namespace cw
