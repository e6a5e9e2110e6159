#include "core/animation/gltf_animation_export.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "core/base/error.h"
#include "core/io/gltf_io.h"
#include "core/base/resources.h"

namespace cw {
namespace {

// The glTF vertices of a mesh: which mesh vertex (and UV) each one takes, and the triangles.
struct ExportVertices {
  std::vector<int> vertex;  // glTF vertex -> mesh vertex
  std::vector<int> uv;      // glTF vertex -> mesh UV (empty without UVs)
  std::vector<uint32_t> indices;
  std::vector<int> triangle_face;  // mesh face of each triangle in `indices`
};

ExportVertices export_vertices(const Mesh& mesh, const std::string& path) {
  ExportVertices out;
  const bool has_uv = mesh.UV.rows() > 0 && mesh.FUV.size() == mesh.F.size();
  if (!has_uv) {
    out.vertex.resize(static_cast<size_t>(mesh.V.rows()));
    std::iota(out.vertex.begin(), out.vertex.end(), 0);
    for (size_t fi = 0; fi < mesh.F.size(); ++fi) {
      const auto& f = mesh.F[fi];
      for (size_t k = 1; k + 1 < f.size(); ++k) {
        for (int c : {f[0], f[k], f[k + 1]}) out.indices.push_back(static_cast<uint32_t>(c));
        out.triangle_face.push_back(static_cast<int>(fi));
      }
    }
    return out;
  }
  std::unordered_map<int64_t, uint32_t> corner_to_vertex;
  auto vertex_of = [&](int v, int t) {
    if (t < 0 || t >= mesh.UV.rows()) throw Error(path, "texture coordinate index out of range in the mesh");
    const int64_t key = static_cast<int64_t>(v) * mesh.UV.rows() + t;
    auto [it, inserted] = corner_to_vertex.emplace(key, static_cast<uint32_t>(out.vertex.size()));
    if (inserted) {
      out.vertex.push_back(v);
      out.uv.push_back(t);
    }
    return it->second;
  };
  for (size_t fi = 0; fi < mesh.F.size(); ++fi) {
    const auto& f = mesh.F[fi];
    const auto& ft = mesh.FUV[fi];
    if (ft.size() != f.size()) throw Error(path, "face " + std::to_string(fi + 1) + " has a UV index per corner missing");
    for (size_t k = 1; k + 1 < f.size(); ++k) {
      for (size_t c : {size_t(0), k, k + 1}) out.indices.push_back(vertex_of(f[c], ft[c]));
      out.triangle_face.push_back(static_cast<int>(fi));
    }
  }
  return out;
}

// Appends 4-byte aligned blocks to buffer 0 and describes them.
struct ModelBuilder {
  tinygltf::Model model;

  ModelBuilder(const std::string& generator) {
    model.asset.version = "2.0";
    model.asset.generator = generator;
    model.buffers.emplace_back();
  }

  int add_view(const void* bytes, size_t size, int target) { return append_buffer_view(model, bytes, size, target); }

  // Float accessor of `components` per element; min/max computed when asked.
  int add_floats(const std::vector<float>& values, int components, int type, bool min_max, int target = 0) {
    tinygltf::Accessor a;
    a.bufferView = add_view(values.data(), values.size() * sizeof(float), target);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.count = values.size() / static_cast<size_t>(components);
    a.type = type;
    if (min_max && a.count > 0) {
      a.minValues.assign(static_cast<size_t>(components), std::numeric_limits<double>::infinity());
      a.maxValues.assign(static_cast<size_t>(components), -std::numeric_limits<double>::infinity());
      for (size_t i = 0; i < values.size(); ++i) {
        const size_t c = i % static_cast<size_t>(components);
        a.minValues[c] = std::min(a.minValues[c], double(values[i]));
        a.maxValues[c] = std::max(a.maxValues[c], double(values[i]));
      }
    }
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  }

  template <typename T>
  int add_integers(const std::vector<T>& values, int component_type, int type, size_t count, int target) {
    tinygltf::Accessor a;
    a.bufferView = add_view(values.data(), values.size() * sizeof(T), target);
    a.componentType = component_type;
    a.count = count;
    a.type = type;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  }

  std::string serialise(bool binary, const std::string& path) {
    std::ostringstream stream;
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, stream, !binary, binary))
      throw Error(path, "glTF serialisation failed");
    return stream.str();
  }
};

void check_times(const std::vector<double>& times, const std::string& path) {
  if (times.empty()) throw Error(path, "animation has no frames");
  for (size_t k = 0; k < times.size(); ++k) {
    if (!std::isfinite(times[k])) throw Error(path, "frame " + std::to_string(k) + " has a NaN or infinite time");
    // Strictly increasing also after conversion to float (that is what the file stores).
    if (k > 0 && !(float(times[k]) > float(times[k - 1])))
      throw Error(path, "frame times must increase: frame " + std::to_string(k) + " is at " +
                            std::to_string(times[k]) + ", frame " + std::to_string(k - 1) + " at " +
                            std::to_string(times[k - 1]));
  }
}

bool binary_for(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == "glb") return true;
  if (ext == "gltf") return false;
  throw Error(path, "animated export writes .glb or .gltf, not '." + ext + "'");
}

// Base primitive attributes shared by both exports. Returns the primitive.
tinygltf::Primitive base_primitive(ModelBuilder& b, const Mesh& mesh, const ExportVertices& ev,
                                   const Eigen::MatrixXd& normals) {
  const size_t n = ev.vertex.size();
  std::vector<float> pos(3 * n), nor;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) pos[3 * i + c] = float(mesh.V(ev.vertex[i], c));
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.attributes["POSITION"] = b.add_floats(pos, 3, TINYGLTF_TYPE_VEC3, true, TINYGLTF_TARGET_ARRAY_BUFFER);
  if (normals.rows()) {
    nor.resize(3 * n);
    for (size_t i = 0; i < n; ++i) {
      Eigen::Vector3d v = normals.row(ev.vertex[i]).transpose();
      if (!(v.norm() > 0)) v = Eigen::Vector3d::UnitY();  // isolated vertex: any unit vector is valid
      v.normalize();
      for (int c = 0; c < 3; ++c) nor[3 * i + c] = float(v(c));
    }
    prim.attributes["NORMAL"] = b.add_floats(nor, 3, TINYGLTF_TYPE_VEC3, false, TINYGLTF_TARGET_ARRAY_BUFFER);
  }
  if (!ev.uv.empty()) {
    std::vector<float> uv(2 * n);
    for (size_t i = 0; i < n; ++i) {
      uv[2 * i] = float(mesh.UV(ev.uv[i], 0));
      uv[2 * i + 1] = float(1.0 - mesh.UV(ev.uv[i], 1));  // OBJ v-up -> glTF v-down
    }
    prim.attributes["TEXCOORD_0"] = b.add_floats(uv, 2, TINYGLTF_TYPE_VEC2, false, TINYGLTF_TARGET_ARRAY_BUFFER);
  }
  return prim;
}

// The mesh's primitives: `prim` (attributes and morph targets) once per material of a glTF source,
// each with that material's triangles and the source's materials and textures copied over; a mesh
// without a glTF source (or whose faces no longer match it) gets one primitive with the default material.
std::vector<tinygltf::Primitive> material_primitives(ModelBuilder& b, const Mesh& mesh, const ExportVertices& ev,
                                                     const tinygltf::Primitive& prim) {
  std::map<int, std::vector<uint32_t>> by_material;
  const bool keep = mesh.gltf && mesh.gltf->model && mesh.gltf->face_material.size() == mesh.F.size() &&
                    !mesh.gltf->model->materials.empty();
  for (size_t t = 0; t < ev.triangle_face.size(); ++t) {
    int material = keep ? mesh.gltf->face_material[static_cast<size_t>(ev.triangle_face[t])] : -1;
    if (material >= static_cast<int>(keep ? mesh.gltf->model->materials.size() : 0)) material = -1;
    auto& idx = by_material[material];
    idx.insert(idx.end(), ev.indices.begin() + static_cast<long>(3 * t), ev.indices.begin() + static_cast<long>(3 * t + 3));
  }
  if (keep) copy_materials(*mesh.gltf->model, b.model);
  // Faces without a material get the plain non-metallic default (glTF's own default is fully
  // metallic and renders black in viewers without an environment map).
  int default_material = -1;
  std::vector<tinygltf::Primitive> out;
  for (const auto& [material, idx] : by_material) {
    tinygltf::Primitive p = prim;
    if (material < 0 && default_material < 0) default_material = add_default_material(b.model);
    p.material = material < 0 ? default_material : material;
    p.indices = b.add_integers(idx, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, idx.size(),
                               TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    out.push_back(std::move(p));
  }
  return out;
}

void check_base_mesh(const Mesh& mesh, const std::string& path) {
  if (mesh.path.empty()) {
    Mesh m = mesh;
    m.path = path;
    check_mesh(m);
  } else {
    check_mesh(mesh);
  }
  if (triangulate(mesh.F).rows() == 0) throw Error(path, "mesh has no faces to export");
}

int add_time_input(ModelBuilder& b, const std::vector<double>& times) {
  std::vector<float> t(times.begin(), times.end());
  return b.add_floats(t, 1, TINYGLTF_TYPE_SCALAR, true);
}

// JOINTS_n / WEIGHTS_n (n = 0 .. K/4 - 1) of `influences` on the glTF vertices: unsigned byte joint
// indices up to 256 joints, unsigned short beyond.
void add_influence_attributes(ModelBuilder& b, tinygltf::Primitive& prim, const ExportVertices& ev,
                              const SkinInfluences& influences, size_t joint_count, const std::string& path) {
  if (joint_count > 65536) throw Error(path, "too many joints for glTF skinning");
  const size_t n = ev.vertex.size();
  std::vector<float> w(4 * n);
  std::vector<uint16_t> j(4 * n);
  for (int set = 0; set < influences.influences() / 4; ++set) {
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 4; ++c) {
        w[4 * i + static_cast<size_t>(c)] = influences.weights(ev.vertex[i], 4 * set + c);
        j[4 * i + static_cast<size_t>(c)] = static_cast<uint16_t>(influences.joints(ev.vertex[i], 4 * set + c));
      }
    const std::string suffix = "_" + std::to_string(set);
    if (joint_count <= 256) {
      const std::vector<uint8_t> j8(j.begin(), j.end());
      prim.attributes["JOINTS" + suffix] = b.add_integers(j8, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_TYPE_VEC4,
                                                          n, TINYGLTF_TARGET_ARRAY_BUFFER);
    } else {
      prim.attributes["JOINTS" + suffix] = b.add_integers(j, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4,
                                                          n, TINYGLTF_TARGET_ARRAY_BUFFER);
    }
    prim.attributes["WEIGHTS" + suffix] = b.add_floats(w, 4, TINYGLTF_TYPE_VEC4, false, TINYGLTF_TARGET_ARRAY_BUFFER);
  }
}

// The skinned mesh as node 0 (a root without transform, as the spec asks) with skin 0, and the scene
// that holds it (the caller adds the joints' roots).
tinygltf::Scene add_skinned_mesh(ModelBuilder& b, const Mesh& mesh, const ExportVertices& ev,
                                 const tinygltf::Primitive& prim, const std::string& name) {
  tinygltf::Mesh gmesh;
  gmesh.name = name;
  gmesh.primitives = material_primitives(b, mesh, ev, prim);
  b.model.meshes.push_back(gmesh);
  tinygltf::Node mesh_node;
  mesh_node.name = name;
  mesh_node.mesh = 0;
  mesh_node.skin = 0;
  b.model.nodes.push_back(mesh_node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  return scene;
}

int add_inverse_bind_matrices(ModelBuilder& b, const std::vector<Eigen::Matrix4d>& matrices) {
  std::vector<float> ibm(16 * matrices.size());
  for (size_t j = 0; j < matrices.size(); ++j) {
    Eigen::Matrix4d m = matrices[j];
    m.row(3) << 0, 0, 0, 1;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) ibm[16 * j + static_cast<size_t>(4 * c + r)] = float(m(r, c));  // column-major
  }
  return b.add_floats(ibm, 16, TINYGLTF_TYPE_MAT4, false);
}

// One sampler (shared time input) and channel animating `target` ("rotation", "translation") of `node`.
void add_node_channel(ModelBuilder& b, tinygltf::Animation& anim, int input, int node, const char* target,
                      const std::vector<float>& values, int type, bool step) {
  tinygltf::AnimationSampler sampler;
  sampler.input = input;
  sampler.output = b.add_floats(values, tinygltf::GetNumComponentsInType(static_cast<uint32_t>(type)), type, false);
  sampler.interpolation = step ? "STEP" : "LINEAR";
  anim.samplers.push_back(sampler);
  tinygltf::AnimationChannel channel;
  channel.sampler = static_cast<int>(anim.samplers.size()) - 1;
  channel.target_node = node;
  channel.target_path = target;
  anim.channels.push_back(channel);
}

}  // namespace

std::string format_morph_animation(const Mesh& base, const std::vector<double>& times,
                                   const std::vector<Eigen::MatrixXd>& frames, bool binary,
                                   const MorphExportOptions& options, const std::string& path) {
  check_base_mesh(base, path);
  check_times(times, path);
  if (frames.size() != times.size())
    throw Error(path, std::to_string(frames.size()) + " frames for " + std::to_string(times.size()) + " times");
  for (size_t k = 0; k < frames.size(); ++k) {
    if (frames[k].rows() != base.V.rows() || frames[k].cols() != 3)
      throw Error(path, "frame " + std::to_string(k) + " has " + std::to_string(frames[k].rows()) +
                            " positions for a mesh of " + std::to_string(base.V.rows()) + " vertices");
    if (!frames[k].allFinite()) throw Error(path, "frame " + std::to_string(k) + " has NaN or infinite positions");
  }
  const ExportVertices ev = export_vertices(base, path);
  const Eigen::MatrixXi T = triangulate(base.F);
  const Eigen::MatrixXd base_normals = options.normals ? vertex_normals(base.V, T) : Eigen::MatrixXd();

  ModelBuilder b("cagewarp");
  tinygltf::Primitive prim = base_primitive(b, base, ev, base_normals);
  const size_t n = ev.vertex.size();
  const size_t K = frames.size();
  std::vector<float> delta(3 * n);
  for (size_t k = 0; k < K; ++k) {
    std::map<std::string, int> target;
    // Displacement in float of the difference, so base + delta reproduces the frame to float precision.
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        delta[3 * i + c] = float(frames[k](ev.vertex[i], c) - base.V(ev.vertex[i], c));
    target["POSITION"] = b.add_floats(delta, 3, TINYGLTF_TYPE_VEC3, true, TINYGLTF_TARGET_ARRAY_BUFFER);
    if (options.normals) {
      const Eigen::MatrixXd Nk = vertex_normals(frames[k], T);
      for (size_t i = 0; i < n; ++i) {
        Eigen::Vector3d nk = Nk.row(ev.vertex[i]).transpose(), n0 = base_normals.row(ev.vertex[i]).transpose();
        if (!(nk.norm() > 0)) nk = Eigen::Vector3d::UnitY();
        if (!(n0.norm() > 0)) n0 = Eigen::Vector3d::UnitY();
        const Eigen::Vector3d d = nk.normalized() - n0.normalized();
        for (int c = 0; c < 3; ++c) delta[3 * i + c] = float(d(c));
      }
      target["NORMAL"] = b.add_floats(delta, 3, TINYGLTF_TYPE_VEC3, false, TINYGLTF_TARGET_ARRAY_BUFFER);
    }
    prim.targets.push_back(target);
  }
  tinygltf::Mesh gmesh;
  gmesh.name = options.name;
  gmesh.primitives = material_primitives(b, base, ev, prim);
  gmesh.weights.assign(K, 0.0);
  b.model.meshes.push_back(gmesh);

  tinygltf::Node node;
  node.name = options.name;
  node.mesh = 0;
  b.model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  b.model.scenes.push_back(scene);
  b.model.defaultScene = 0;

  // One-hot weights: at times[k] target k has weight 1.
  std::vector<float> weights(K * K, 0.0f);
  for (size_t k = 0; k < K; ++k) weights[k * K + k] = 1.0f;
  tinygltf::AnimationSampler sampler;
  sampler.input = add_time_input(b, times);
  sampler.output = b.add_floats(weights, 1, TINYGLTF_TYPE_SCALAR, false);
  sampler.interpolation = options.step || K == 1 ? "STEP" : "LINEAR";
  tinygltf::AnimationChannel channel;
  channel.sampler = 0;
  channel.target_node = 0;
  channel.target_path = "weights";
  tinygltf::Animation anim;
  anim.name = options.name;
  anim.samplers.push_back(sampler);
  anim.channels.push_back(channel);
  b.model.animations.push_back(anim);
  return b.serialise(binary, path);
}

void write_morph_animation(const std::string& path, const Mesh& base, const std::vector<double>& times,
                           const std::vector<Eigen::MatrixXd>& frames, const MorphExportOptions& options) {
  const bool binary = binary_for(path);
  write_file_atomic(path, format_morph_animation(base, times, frames, binary, options, path));
}

void top4_influences(const Eigen::MatrixXd& weights, Eigen::MatrixXi& joints, Eigen::MatrixXf& top_weights) {
  SkinInfluences top = topk_skin_weights(weights, 4);
  joints = std::move(top.joints);
  top_weights = std::move(top.weights);
}

std::string format_skinned_animation(const Mesh& mesh, const SkinnedAnimation& animation, bool binary,
                                     const std::string& path) {
  check_base_mesh(mesh, path);
  const Skeleton& skeleton = animation.skeleton;
  skeleton.validate(path);
  check_times(animation.times, path);
  const size_t B = skeleton.joints.size();
  if (animation.weights.rows() != mesh.V.rows() || animation.weights.cols() != static_cast<Eigen::Index>(B))
    throw Error(path, "skinning weights are " + std::to_string(animation.weights.rows()) + "x" +
                          std::to_string(animation.weights.cols()) + " but the mesh has " +
                          std::to_string(mesh.V.rows()) + " vertices and the skeleton " + std::to_string(B) +
                          " joints");
  if (!animation.weights.allFinite()) throw Error(path, "skinning weights have NaN or infinite entries");
  if (animation.poses.size() != animation.times.size())
    throw Error(path, std::to_string(animation.poses.size()) + " poses for " +
                          std::to_string(animation.times.size()) + " times");
  for (size_t k = 0; k < animation.poses.size(); ++k) {
    if (animation.poses[k].size() != B)
      throw Error(path, "pose " + std::to_string(k) + " has " + std::to_string(animation.poses[k].size()) +
                            " rotations for " + std::to_string(B) + " joints");
    for (const auto& q : animation.poses[k])
      if (!q.coeffs().allFinite() || !(q.norm() > 0))
        throw Error(path, "pose " + std::to_string(k) + " has an invalid rotation");
  }

  const ExportVertices ev = export_vertices(mesh, path);
  ModelBuilder b("cagewarp");
  tinygltf::Primitive prim = base_primitive(b, mesh, ev, vertex_normals(mesh.V, triangulate(mesh.F)));

  add_influence_attributes(b, prim, ev, topk_skin_weights(animation.weights, 4), B, path);

  tinygltf::Scene scene = add_skinned_mesh(b, mesh, ev, prim, animation.name);  // node 0; nodes 1..B: joints
  for (size_t j = 0; j < B; ++j) {
    const Joint& joint = skeleton.joints[j];
    tinygltf::Node node;
    node.name = joint.name.empty() ? "joint" + std::to_string(j) : joint.name;
    node.translation = {joint.translation.x(), joint.translation.y(), joint.translation.z()};
    const Eigen::Quaterniond q = joint.rotation.normalized();
    node.rotation = {q.x(), q.y(), q.z(), q.w()};
    b.model.nodes.push_back(node);
    if (joint.parent < 0) scene.nodes.push_back(static_cast<int>(j + 1));
    else b.model.nodes[static_cast<size_t>(joint.parent) + 1].children.push_back(static_cast<int>(j + 1));
  }
  b.model.scenes.push_back(scene);
  b.model.defaultScene = 0;

  const std::vector<Eigen::Affine3d> rest = skeleton.rest_transforms();
  std::vector<Eigen::Matrix4d> inverse_bind;
  for (size_t j = 0; j < B; ++j) inverse_bind.push_back(rest[j].inverse(Eigen::Isometry).matrix());
  tinygltf::Skin skin;
  skin.name = animation.name;
  skin.inverseBindMatrices = add_inverse_bind_matrices(b, inverse_bind);
  for (size_t j = 0; j < B; ++j) skin.joints.push_back(static_cast<int>(j + 1));
  skin.skeleton = 1;
  if (skeleton.joints.size() > 1)
    for (size_t j = 1; j < B; ++j)
      if (skeleton.joints[j].parent < 0) skin.skeleton = -1;  // several roots: no common skeleton root
  b.model.skins.push_back(skin);

  tinygltf::Animation anim;
  anim.name = animation.name;
  const int input = add_time_input(b, animation.times);
  const size_t K = animation.times.size();
  for (size_t j = 0; j < B; ++j) {
    std::vector<float> q(4 * K);
    for (size_t k = 0; k < K; ++k) {
      Eigen::Quaterniond r = (skeleton.joints[j].rotation * animation.poses[k][j].normalized()).normalized();
      if (k > 0) {  // keep neighbouring keys in the same hemisphere so slerp takes the short way
        const Eigen::Quaterniond prev(q[4 * (k - 1) + 3], q[4 * (k - 1)], q[4 * (k - 1) + 1], q[4 * (k - 1) + 2]);
        if (prev.dot(r) < 0) r.coeffs() = -r.coeffs();
      }
      q[4 * k] = float(r.x());
      q[4 * k + 1] = float(r.y());
      q[4 * k + 2] = float(r.z());
      q[4 * k + 3] = float(r.w());
    }
    add_node_channel(b, anim, input, static_cast<int>(j + 1), "rotation", q, TINYGLTF_TYPE_VEC4,
                     animation.step || K == 1);
  }
  b.model.animations.push_back(anim);
  return b.serialise(binary, path);
}

void write_skinned_animation(const std::string& path, const Mesh& mesh, const SkinnedAnimation& animation) {
  const bool binary = binary_for(path);
  write_file_atomic(path, format_skinned_animation(mesh, animation, binary, path));
}

std::string format_cage_skin_animation(const Mesh& mesh, const CageSkinAnimation& animation, bool binary,
                                       const std::string& path) {
  check_base_mesh(mesh, path);
  check_times(animation.times, path);
  const Eigen::Index J = animation.rest_joints.rows();
  if (J > kMaxCageSkinJoints)
    throw Error(path, "a cage skin needs one joint per cage vertex: " + std::to_string(J) +
                          " joints is more than the 65,535 a glTF skin can index");
  if (J < 1 || animation.rest_joints.cols() != 3 || !animation.rest_joints.allFinite())
    throw Error(path, "a cage skin needs #joints x 3 finite rest joint positions");
  const SkinInfluences& inf = animation.influences;
  const int K = inf.influences();
  if (K < 4 || K % 4 != 0)
    throw Error(path, "skin influences must be a positive multiple of 4, got " + std::to_string(K));
  if (inf.joints.rows() != mesh.V.rows() || inf.weights.rows() != mesh.V.rows() || inf.weights.cols() != K)
    throw Error(path, "skin influences are given for " + std::to_string(inf.joints.rows()) + " vertices, the mesh has " +
                          std::to_string(mesh.V.rows()));
  if (inf.joints.size() > 0 && (inf.joints.minCoeff() < 0 || inf.joints.maxCoeff() >= J))
    throw Error(path, "a skin joint index is outside 0.." + std::to_string(J - 1));
  if (!inf.weights.allFinite() || (inf.weights.size() > 0 && inf.weights.minCoeff() < 0))
    throw Error(path, "skin weights must be finite and non-negative");
  if (animation.joint_positions.size() != animation.times.size())
    throw Error(path, std::to_string(animation.joint_positions.size()) + " cage poses for " +
                          std::to_string(animation.times.size()) + " times");
  for (size_t k = 0; k < animation.joint_positions.size(); ++k)
    if (animation.joint_positions[k].rows() != J || animation.joint_positions[k].cols() != 3 ||
        !animation.joint_positions[k].allFinite())
      throw Error(path, "cage pose " + std::to_string(k) + " is not " + std::to_string(J) + " finite points");

  const ExportVertices ev = export_vertices(mesh, path);
  ModelBuilder b("cagewarp");
  tinygltf::Primitive prim = base_primitive(b, mesh, ev, vertex_normals(mesh.V, triangulate(mesh.F)));
  add_influence_attributes(b, prim, ev, inf, static_cast<size_t>(J), path);
  tinygltf::Scene scene = add_skinned_mesh(b, mesh, ev, prim, animation.name);

  // Node 1: the root; nodes 2 .. J+1: one translation-only joint per cage vertex, children of the root.
  tinygltf::Node root;
  root.name = animation.name + "_cage";
  std::vector<Eigen::Matrix4d> inverse_bind;
  tinygltf::Skin skin;
  skin.name = animation.name;
  for (Eigen::Index j = 0; j < J; ++j) {
    const Eigen::Vector3d c = animation.rest_joints.row(j).transpose();
    tinygltf::Node node;
    node.name = "cage_vertex_" + std::to_string(j);
    node.translation = {c.x(), c.y(), c.z()};
    b.model.nodes.push_back(node);
    root.children.push_back(static_cast<int>(j + 2));
    skin.joints.push_back(static_cast<int>(j + 2));
    Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
    inv.block<3, 1>(0, 3) = -c;
    inverse_bind.push_back(inv);
  }
  b.model.nodes.insert(b.model.nodes.begin() + 1, root);
  scene.nodes.push_back(1);
  b.model.scenes.push_back(scene);
  b.model.defaultScene = 0;
  skin.inverseBindMatrices = add_inverse_bind_matrices(b, inverse_bind);
  skin.skeleton = 1;
  b.model.skins.push_back(skin);

  tinygltf::Animation anim;
  anim.name = animation.name;
  const int input = add_time_input(b, animation.times);
  const size_t T = animation.times.size();
  std::vector<float> p(3 * T);
  for (Eigen::Index j = 0; j < J; ++j) {
    for (size_t k = 0; k < T; ++k)
      for (int c = 0; c < 3; ++c) p[3 * k + static_cast<size_t>(c)] = float(animation.joint_positions[k](j, c));
    add_node_channel(b, anim, input, static_cast<int>(j + 2), "translation", p, TINYGLTF_TYPE_VEC3,
                     animation.step || T == 1);
  }
  b.model.animations.push_back(anim);
  return b.serialise(binary, path);
}

void write_cage_skin_animation(const std::string& path, const Mesh& mesh, const CageSkinAnimation& animation) {
  const bool binary = binary_for(path);
  write_file_atomic(path, format_cage_skin_animation(mesh, animation, binary, path));
}

}  // namespace cw
