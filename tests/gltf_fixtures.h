#pragma once
// Hand-built glTF 2.0 test files (JSON written directly, not through the code under test):
// a small buffer/accessor builder, .gltf (data URI) and .glb serialisation, and a textured scene with
// a node hierarchy (TRS parent, matrix child) and a mesh instanced by two nodes.
#include <nlohmann/json.hpp>

#include <Eigen/Geometry>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace cw_test {

inline std::string base64(const std::vector<uint8_t>& data) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < data.size(); i += 3) {
    const uint32_t v = (data[i] << 16) | (data[i + 1] << 8) | data[i + 2];
    for (int s = 18; s >= 0; s -= 6) out += table[(v >> s) & 63];
  }
  if (i + 1 == data.size()) {
    const uint32_t v = data[i] << 16;
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == data.size()) {
    const uint32_t v = (data[i] << 16) | (data[i + 1] << 8);
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

// 2x2 RGB PNG (red, green / blue, white).
inline std::vector<uint8_t> tiny_png() {
  return {0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00,
          0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x02, 0x08, 0x02, 0x00, 0x00, 0x00, 0xfd, 0xd4, 0x9a, 0x73, 0x00,
          0x00, 0x00, 0x12, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xf8, 0xcf, 0xc0, 0xc0, 0x00, 0xc2, 0x0c,
          0xff, 0x41, 0x00, 0x00, 0x26, 0xe8, 0x06, 0xfa, 0x12, 0x40, 0x5f, 0xcc, 0x00, 0x00, 0x00, 0x00, 0x49,
          0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
}

struct GltfBuilder {
  nlohmann::json j = {{"asset", {{"version", "2.0"}}}};
  std::vector<uint8_t> bin;

  int add_view(const void* data, size_t size, int target = 0, int stride = 0) {
    while (bin.size() % 4) bin.push_back(0);
    nlohmann::json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}};
    if (target) v["target"] = target;
    if (stride) v["byteStride"] = stride;
    const auto* p = static_cast<const uint8_t*>(data);
    bin.insert(bin.end(), p, p + size);
    j["bufferViews"].push_back(v);
    return static_cast<int>(j["bufferViews"].size()) - 1;
  }
  int add_accessor(int view, int component_type, size_t count, const char* type) {
    j["accessors"].push_back({{"bufferView", view}, {"componentType", component_type}, {"count", count}, {"type", type}});
    return static_cast<int>(j["accessors"].size()) - 1;
  }
  int add_floats(const std::vector<float>& values, int components, const char* type, bool bounds, int target = 34962) {
    const int view = add_view(values.data(), values.size() * 4, target);
    const int a = add_accessor(view, 5126, values.size() / components, type);
    if (bounds) {
      std::vector<float> lo(components, 1e30f), hi(components, -1e30f);
      for (size_t i = 0; i < values.size(); ++i) {
        lo[i % components] = std::min(lo[i % components], values[i]);
        hi[i % components] = std::max(hi[i % components], values[i]);
      }
      j["accessors"][a]["min"] = lo;
      j["accessors"][a]["max"] = hi;
    }
    return a;
  }
  template <class T>
  int add_indices(const std::vector<T>& values) {
    const int ct = sizeof(T) == 1 ? 5121 : sizeof(T) == 2 ? 5123 : 5125;
    const int view = add_view(values.data(), values.size() * sizeof(T), 34963);
    return add_accessor(view, ct, values.size(), "SCALAR");
  }
  void add_texture(const std::vector<uint8_t>& png) {
    const int view = add_view(png.data(), png.size());
    j["images"].push_back({{"bufferView", view}, {"mimeType", "image/png"}});
    j["samplers"].push_back({{"magFilter", 9729}, {"minFilter", 9729}});
    j["textures"].push_back({{"source", 0}, {"sampler", 0}});
  }
  std::string gltf_text() const {
    nlohmann::json out = j;
    if (bin.empty()) return out.dump();
    out["buffers"] = {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}};
    return out.dump();
  }
  std::string glb_bytes() const {
    nlohmann::json out = j;
    std::vector<uint8_t> padded = bin;
    while (padded.size() % 4) padded.push_back(0);
    out["buffers"] = {{{"byteLength", bin.size()}}};
    std::string json = out.dump();
    while (json.size() % 4) json += ' ';
    std::string glb;
    auto u32 = [&](uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
    glb += "glTF";
    u32(2);
    u32(static_cast<uint32_t>(12 + 8 + json.size() + 8 + padded.size()));
    u32(static_cast<uint32_t>(json.size()));
    u32(0x4E4F534A);
    glb += json;
    u32(static_cast<uint32_t>(padded.size()));
    u32(0x004E4942);
    glb.append(reinterpret_cast<const char*>(padded.data()), padded.size());
    return glb;
  }
};

// Quad in the xy plane (4 vertices, 2 triangles, uint16 indices) with NORMAL, TEXCOORD_0 and a textured
// material. Node 0: TRS parent (translation, 90 degrees about z, uniform scale 2) with child node 1
// (matrix: translation (0,0,5)) holding mesh 0; node 2 (translation (10,0,0)) instances mesh 0 again.
struct TexturedScene {
  GltfBuilder b;
  std::vector<float> positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  std::vector<float> uvs = {0, 1, 1, 1, 1, 0, 0, 0};
  Eigen::Matrix4d world_child, world_instance;

  TexturedScene() {
    const int pos = b.add_floats(positions, 3, "VEC3", true);
    const int nrm = b.add_floats({0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}, 3, "VEC3", false);
    const int uv = b.add_floats(uvs, 2, "VEC2", false);
    const int idx = b.add_indices(std::vector<uint16_t>{0, 1, 2, 0, 2, 3});
    b.add_texture(tiny_png());
    b.j["materials"].push_back({{"name", "painted"},
                                {"pbrMetallicRoughness",
                                 {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.5}}}});
    b.j["meshes"].push_back(
        {{"name", "quad"},
         {"primitives",
          {{{"attributes", {{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uv}}}, {"indices", idx}, {"material", 0}}}}});
    const double s = std::sqrt(0.5);
    b.j["nodes"].push_back({{"name", "parent"},
                            {"translation", {1.0, 2.0, 3.0}},
                            {"rotation", {0.0, 0.0, s, s}},
                            {"scale", {2.0, 2.0, 2.0}},
                            {"children", {1}}});
    b.j["nodes"].push_back({{"name", "child"}, {"mesh", 0}, {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1}}});
    b.j["nodes"].push_back({{"name", "instance"}, {"mesh", 0}, {"translation", {10.0, 0.0, 0.0}}});
    b.j["scenes"].push_back({{"nodes", {0, 2}}});
    b.j["scene"] = 0;

    Eigen::Affine3d parent = Eigen::Affine3d::Identity();
    parent.translate(Eigen::Vector3d(1, 2, 3));
    parent.rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
    parent.scale(2.0);
    Eigen::Matrix4d child = Eigen::Matrix4d::Identity();
    child(2, 3) = 5;
    world_child = parent.matrix() * child;
    world_instance = Eigen::Matrix4d::Identity();
    world_instance(0, 3) = 10;
  }

  Eigen::MatrixXd expected_world() const {
    Eigen::MatrixXd V(8, 3);
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector4d p(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2], 1);
      V.row(i) = (world_child * p).head<3>().transpose();
      V.row(4 + i) = (world_instance * p).head<3>().transpose();
    }
    return V;
  }
};

}  // namespace cw_test
