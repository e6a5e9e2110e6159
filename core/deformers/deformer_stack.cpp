#include "core/deformers/deformer_stack.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <cstdint>
#include <cstring>
#include <functional>
#include <list>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <variant>

#include "core/coordinates/cage_binding.h"
#include "core/base/error.h"
#include "core/deformers/ffd_lattice.h"
#include "core/deformers/global_deformations.h"
#include "core/io/json_depth.h"
#include "core/io/obj_io.h"
#include "core/deformers/pick_and_pull.h"
#include "core/deformers/polyline_deformer.h"
#include "core/base/resources.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace cw {

namespace {

struct LatticeSpec {
  std::array<int, 3> dims{2, 2, 2};
  LatticeInterpolation interpolation = LatticeInterpolation::Trilinear;
  bool fit_mesh = true;
  double margin = 0.01;
  Lattice box;                // fit == "box"
  bool has_points = false;
  Eigen::MatrixXd points;     // posed lattice points
};

struct CageSpec {
  std::string cage_path, pose_path;  // absolute
  Mesh cage;
  Eigen::MatrixXd posed;
  CoordMethod method = CoordMethod::MeanValue;
  BindOptions options;
};

struct PolylineSpec {
  Eigen::MatrixXd rest, posed;
  PolylineBindOptions options;
};

struct Entry {
  std::string type;
  json source;  // the entry as written (saved back with updated paths / enabled flag)
  std::variant<TwistParams, TaperParams, BendParams, LatticeSpec, CageSpec, Pick, PolylineSpec> params;
  std::vector<std::shared_ptr<const Entry>> children;
  std::vector<bool> children_enabled;
};

using PointMap = std::function<Eigen::MatrixXd(const Eigen::MatrixXd&)>;

// Reads the fields of one JSON object, remembering which were used so that unknown (misspelt) fields
// are reported instead of silently ignored.
class Fields {
 public:
  explicit Fields(const json& j) : j_(j) {
    if (!j.is_object()) throw Error("must be a JSON object");
  }
  bool has(const std::string& key) {
    used_.insert(key);
    return j_.contains(key);
  }
  const json& at(const std::string& key) {
    if (!has(key)) throw Error("missing field '" + key + "'");
    return j_.at(key);
  }
  double number(const std::string& key) { return to_number(at(key), key); }
  double number(const std::string& key, double fallback) { return has(key) ? number(key) : fallback; }
  int integer(const std::string& key, int fallback) {
    if (!has(key)) return fallback;
    return to_integer(j_.at(key), key);
  }
  int integer(const std::string& key) {
    at(key);
    return integer(key, 0);
  }
  bool boolean(const std::string& key, bool fallback) {
    if (!has(key)) return fallback;
    if (!j_.at(key).is_boolean()) throw Error("field '" + key + "' must be true or false");
    return j_.at(key).get<bool>();
  }
  std::string string(const std::string& key) {
    const json& v = at(key);
    if (!v.is_string()) throw Error("field '" + key + "' must be a string");
    return v.get<std::string>();
  }
  std::string string(const std::string& key, const std::string& fallback) { return has(key) ? string(key) : fallback; }
  Eigen::Vector3d vec3(const std::string& key) {
    const json& v = at(key);
    if (!v.is_array() || v.size() != 3) throw Error("field '" + key + "' must be an array of 3 numbers");
    return {to_number(v[0], key), to_number(v[1], key), to_number(v[2], key)};
  }
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& fallback) { return has(key) ? vec3(key) : fallback; }
  Eigen::MatrixXd points(const std::string& key) {
    const json& v = at(key);
    if (!v.is_array()) throw Error("field '" + key + "' must be an array of [x, y, z] points");
    Eigen::MatrixXd P(static_cast<Eigen::Index>(v.size()), 3);
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_array() || v[i].size() != 3)
        throw Error("field '" + key + "': point " + std::to_string(i + 1) + " must be [x, y, z]");
      for (int c = 0; c < 3; ++c) P(static_cast<Eigen::Index>(i), c) = to_number(v[i][c], key);
    }
    return P;
  }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!used_.count(it.key())) throw Error("unknown field '" + it.key() + "'");
  }

  static double to_number(const json& v, const std::string& key) {
    if (!v.is_number()) throw Error("field '" + key + "' must be a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) throw Error("field '" + key + "' is NaN or infinite");
    return x;
  }
  static int to_integer(const json& v, const std::string& key) {
    const double x = to_number(v, key);
    if (x != std::floor(x) || std::abs(x) > 1e9) throw Error("field '" + key + "' must be an integer");
    return static_cast<int>(x);
  }

 private:
  const json& j_;
  std::set<std::string> used_;
};

Eigen::Matrix3d read_orientation(Fields& f) {
  const bool q = f.has("orientation"), m = f.has("rotation");
  if (q && m) throw Error("give either 'orientation' (quaternion) or 'rotation' (matrix), not both");
  if (q) {
    const json& v = f.at("orientation");
    if (!v.is_array() || v.size() != 4) throw Error("field 'orientation' must be a quaternion [w, x, y, z]");
    Eigen::Quaterniond quat(Fields::to_number(v[0], "orientation"), Fields::to_number(v[1], "orientation"),
                            Fields::to_number(v[2], "orientation"), Fields::to_number(v[3], "orientation"));
    if (quat.norm() < 1e-12) throw Error("field 'orientation' is a zero quaternion");
    return quat.normalized().toRotationMatrix();
  }
  if (m) {
    const json& v = f.at("rotation");
    Eigen::Matrix3d R;
    if (!v.is_array() || v.size() != 3) throw Error("field 'rotation' must be a 3 x 3 matrix (3 rows of 3 numbers)");
    for (int r = 0; r < 3; ++r) {
      if (!v[r].is_array() || v[r].size() != 3) throw Error("field 'rotation' must be a 3 x 3 matrix (3 rows of 3 numbers)");
      for (int c = 0; c < 3; ++c) R(r, c) = Fields::to_number(v[r][c], "rotation");
    }
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0)
      throw Error("field 'rotation' is not a rotation matrix");
    return R;
  }
  return Eigen::Matrix3d::Identity();
}

DeformerFrame read_frame(Fields& f) {
  DeformerFrame frame;
  frame.axis = parse_axis(f.string("axis", "z"));
  frame.origin = f.vec3("origin", Eigen::Vector3d::Zero());
  frame.rotation = read_orientation(f);
  return frame;
}

std::string resolve_path(const std::string& file, const fs::path& base) {
  fs::path p(file);
  if (p.is_relative()) p = base / p;
  return p.lexically_normal().string();
}

std::string label(const std::string& kind, size_t index, const json& j) {
  std::string type = j.is_object() && j.contains("type") && j["type"].is_string() ? j["type"].get<std::string>() : "?";
  return kind + " " + std::to_string(index + 1) + " ('" + type + "')";
}

// depth: 0 for a top-level entry, 1 for its children, ...
std::shared_ptr<const Entry> parse_entry(const json& j, const fs::path& base, bool& enabled, int depth);

// Hierarchies deeper than this are refused: real ones have two or three levels, and each level is a
// recursion in parsing and applying (a file of nested "children" must not exhaust the stack).
constexpr int kMaxChildDepth = 16;

std::vector<std::shared_ptr<const Entry>> parse_children(Fields& f, const fs::path& base, std::vector<bool>& enabled,
                                                         int depth) {
  std::vector<std::shared_ptr<const Entry>> out;
  if (!f.has("children")) return out;
  const json& list = f.at("children");
  if (!list.is_array()) throw Error("field 'children' must be an array of deformers");
  if (depth >= kMaxChildDepth && !list.empty())
    throw Error("children nested more than " + std::to_string(kMaxChildDepth) + " levels deep");
  for (size_t c = 0; c < list.size(); ++c) {
    try {
      bool on = true;
      out.push_back(parse_entry(list[c], base, on, depth + 1));
      enabled.push_back(on);
    } catch (const Error& e) {
      throw Error(label("child", c, list[c]) + ": " + e.what());
    }
  }
  return out;
}

std::shared_ptr<const Entry> parse_entry(const json& j, const fs::path& base, bool& enabled, int depth) {
  const bool is_child = depth > 0;
  Fields f(j);
  auto e = std::make_shared<Entry>();
  e->source = j;
  e->type = f.string("type");
  enabled = f.boolean("enabled", true);
  f.has("name");  // free-form label for the editor
  const std::string& t = e->type;
  if (is_child && t != "lattice" && t != "cage")
    throw Error("children must be lattice or cage deformers (their control points are carried by the parent)");
  if (t != "lattice" && t != "cage" && f.has("children"))
    throw Error("only lattice and cage deformers can have children");
  if (t == "twist") {
    TwistParams p;
    p.frame = read_frame(f);
    p.k = f.number("k");
    twist(Eigen::MatrixXd(0, 3), p);  // validates
    e->params = p;
  } else if (t == "taper") {
    TaperParams p;
    p.frame = read_frame(f);
    p.profile = parse_taper_profile(f.string("profile", "slide"));
    p.z_min = f.number("z_min", kUnset);
    p.z_max = f.number("z_max", kUnset);
    p.s0 = f.number("s0", 1.0);
    p.s1 = f.number("s1", 0.0);
    if (!std::isnan(p.z_min) && !std::isnan(p.z_max) && !(p.z_min < p.z_max))
      throw Error("z_min must be less than z_max");
    p.frame.validate("taper");
    e->params = p;
  } else if (t == "bend") {
    BendParams p;
    p.frame = read_frame(f);
    p.z_min = f.number("z_min");
    p.z_max = f.number("z_max");
    p.y0 = f.number("y0", 0.0);
    p.rate = f.number("rate", 1.0);
    p.smooth_tail = f.boolean("smooth_tail", false);
    bend(Eigen::MatrixXd(0, 3), p);  // validates
    e->params = p;
  } else if (t == "lattice") {
    LatticeSpec s;
    const json& d = f.at("dims");
    if (!d.is_array() || d.size() != 3) throw Error("field 'dims' must be [l, m, n]");
    for (int a = 0; a < 3; ++a) s.dims[a] = Fields::to_integer(d[a], "dims");
    s.interpolation = parse_lattice_interpolation(f.string("interpolation", "trilinear"));
    const std::string fit = f.string("fit", "mesh");
    if (fit == "mesh") {
      s.fit_mesh = true;
      s.margin = f.number("margin", 0.01);
      if (s.margin < 0) throw Error("field 'margin' must not be negative");
      if (f.has("origin") || f.has("size")) throw Error("'origin'/'size' need \"fit\": \"box\"");
    } else if (fit == "box") {
      s.fit_mesh = false;
      s.box.origin = f.vec3("origin");
      s.box.size = f.vec3("size");
      s.box.rotation = read_orientation(f);
    } else {
      throw Error("field 'fit' must be \"mesh\" or \"box\", got '" + fit + "'");
    }
    s.box.dims = s.dims;
    s.box.interpolation = s.interpolation;
    if (s.fit_mesh) {
      Lattice probe = s.box;  // dims / point-count checks without a mesh
      probe.validate();
    } else {
      s.box.validate();
    }
    if (f.has("points")) {
      s.has_points = true;
      s.points = f.points("points");
      const int expected = s.dims[0] * s.dims[1] * s.dims[2];
      if (s.points.rows() != expected)
        throw Error("field 'points' has " + std::to_string(s.points.rows()) + " points, dims need " +
                    std::to_string(expected));
    }
    e->params = s;
    e->children = parse_children(f, base, e->children_enabled, depth);
  } else if (t == "cage") {
    CageSpec s;
    s.cage_path = resolve_path(f.string("cage"), base);
    s.pose_path = f.has("pose") ? resolve_path(f.string("pose"), base) : s.cage_path;
    s.method = parse_coord_method(f.string("coords", "mvc"));
    s.options.grid = f.integer("grid", s.options.grid);
    if (s.options.grid < 2) throw Error("field 'grid' must be at least 2");
    s.cage = read_obj(s.cage_path);
    s.posed = read_obj(s.pose_path).V;
    if (s.posed.rows() != s.cage.V.rows())
      throw Error(s.pose_path, "posed cage has " + std::to_string(s.posed.rows()) + " vertices, the cage has " +
                                   std::to_string(s.cage.V.rows()));
    e->params = s;
    e->children = parse_children(f, base, e->children_enabled, depth);
  } else if (t == "pick") {
    Pick p;
    p.vertex = f.integer("vertex");
    const std::string mode = f.string("mode", "rings");
    if (mode == "rings") {
      p.mode = PickMode::Rings;
      p.n = f.integer("n", 4);
      if (p.n < 0) throw Error("field 'n' must be >= 0");
    } else if (mode == "euclidean") {
      p.mode = PickMode::Euclidean;
      p.radius = f.number("radius");
      if (!(p.radius > 0)) throw Error("field 'radius' must be positive");
    } else {
      throw Error("field 'mode' must be \"rings\" or \"euclidean\", got '" + mode + "'");
    }
    p.k = f.number("k", 1.0);
    p.delta = f.vec3("delta");
    if (p.vertex < 0) throw Error("field 'vertex' must be >= 0 (0-based vertex index)");
    e->params = p;
  } else if (t == "polyline") {
    PolylineSpec s;
    s.rest = f.points("rest");
    s.posed = f.points("posed");
    s.options.blend = f.number("blend", s.options.blend);
    if (s.rest.rows() < 2) throw Error("field 'rest' needs at least 2 points");
    if (s.posed.rows() != s.rest.rows())
      throw Error("'posed' has " + std::to_string(s.posed.rows()) + " points, 'rest' has " + std::to_string(s.rest.rows()));
    bind_polyline(Eigen::MatrixXd(0, 3), s.rest, s.options).deform(s.posed);  // validates both
    e->params = s;
  } else {
    throw Error("unknown type");
  }
  f.finish();
  return e;
}


// Memo of deformer bindings. A stack is applied again after every edit (the editor re-parses the
// whole stack each time), but a binding depends only on the positions the deformer receives and on
// its rest-state fields, not on its pose. So dragging a lattice point or a cage handle, or moving a
// slider of a later deformer, re-evaluates with the cached binding instead of binding again.
// Items are matched by key (the entry's rest-state fields) and bit-identical input positions; the
// least recently used go first once there are more than kMaxItems or kMaxBytes in total.
class BindingCache {
 public:
  template <class T, class Make>
  std::shared_ptr<const T> get(const std::string& key, const Eigen::MatrixXd& X, Make&& make) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (auto it = items_.begin(); it != items_.end(); ++it)
        if (it->key == key && same_bits(it->X, X)) {
          items_.splice(items_.begin(), items_, it);
          return std::static_pointer_cast<const T>(items_.front().value);
        }
    }
    auto value = std::make_shared<const T>(make());  // outside the lock: binds can take a while
    const size_t bytes = sizeof(double) * static_cast<size_t>(X.size()) + bytes_of(*value);
    std::lock_guard<std::mutex> lock(mutex_);
    items_.push_front(Item{key, X, value, bytes});
    total_bytes_ += bytes;
    while (items_.size() > 1 && (items_.size() > kMaxItems || total_bytes_ > kMaxBytes)) {
      total_bytes_ -= items_.back().bytes;
      items_.pop_back();
    }
    return value;
  }

 private:
  static constexpr size_t kMaxItems = 16;
  static constexpr size_t kMaxBytes = size_t(1) << 30;
  struct Item {
    std::string key;
    Eigen::MatrixXd X;
    std::shared_ptr<const void> value;
    size_t bytes;
  };
  static bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() &&
           std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
  }
  static size_t bytes_of(const CageBinding& b) { return b.W.memory_bytes(); }
  static size_t bytes_of(const LatticeBinding& b) {
    return sizeof(double) * (b.basis.size() + static_cast<size_t>(b.basis_by_function.size())) + b.W.memory_bytes();
  }
  template <class T>
  static size_t bytes_of(const T&) { return 0; }
  std::mutex mutex_;
  std::list<Item> items_;  // most recently used first
  size_t total_bytes_ = 0;
};

BindingCache& binding_cache() {
  static BindingCache cache;
  return cache;
}

// 64-bit FNV-1a over raw bytes: folds file contents (a cage) or faces into a cache key.
uint64_t fnv1a(const void* data, size_t size, uint64_t h = 1469598103934665603ull) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

uint64_t hash_faces(const Polygons& F, uint64_t h = 1469598103934665603ull) {
  for (const auto& face : F) {
    const uint64_t n = face.size();
    h = fnv1a(&n, sizeof n, h);
    h = fnv1a(face.data(), face.size() * sizeof(int), h);
  }
  return h;
}

// The entry's fields that its binding depends on: everything but the pose, flags and children.
std::string rest_key(const Entry& e, std::initializer_list<const char*> pose_fields) {
  json j = e.source;
  for (const char* field : pose_fields) j.erase(field);
  j.erase("enabled");
  j.erase("children");
  return e.type + ":" + j.dump();
}

// with_matrix: also W (for the GPU path); apply evaluates the factored form and needs no W.
std::shared_ptr<const LatticeBinding> cached_lattice_binding(const Entry& e, const Eigen::MatrixXd& X,
                                                             const Lattice& L, bool with_matrix = false) {
  return binding_cache().get<LatticeBinding>(rest_key(e, {"points"}) + (with_matrix ? ":W" : ""), X, [&] {
    LatticeBindOptions options;
    options.build_weight_matrix = with_matrix;
    return bind_lattice(X, L, options);
  });
}

std::shared_ptr<const CageBinding> cached_cage_binding(const Entry& e, const CageSpec& s, const Eigen::MatrixXd& X) {
  uint64_t h = fnv1a(s.cage.V.data(), sizeof(double) * static_cast<size_t>(s.cage.V.size()));
  h = hash_faces(s.cage.F, h);
  return binding_cache().get<CageBinding>(rest_key(e, {"pose"}) + ":" + std::to_string(h), X,
                                          [&] { return bind_cage(X, s.cage, s.method, s.options); });
}

Eigen::MatrixXd apply_entry(const Entry& e, const Eigen::MatrixXd& X, const Polygons& F, const PointMap* parent);

Eigen::MatrixXd apply_children(const Entry& e, Eigen::MatrixXd X, const Polygons& F, const PointMap& carry) {
  for (size_t c = 0; c < e.children.size(); ++c) {
    if (!e.children_enabled[c]) continue;
    try {
      X = apply_entry(*e.children[c], X, F, &carry);
    } catch (const Error& err) {
      throw Error(label("child", c, e.children[c]->source) + ": " + err.what());
    }
  }
  return X;
}

Eigen::MatrixXd apply_entry(const Entry& e, const Eigen::MatrixXd& X, const Polygons& F, const PointMap* parent) {
  if (const auto* p = std::get_if<TwistParams>(&e.params)) return twist(X, *p);
  if (const auto* p = std::get_if<TaperParams>(&e.params)) return taper(X, *p);
  if (const auto* p = std::get_if<BendParams>(&e.params)) return bend(X, *p);
  if (const auto* p = std::get_if<Pick>(&e.params)) {
    const std::string key = rest_key(e, {"delta"}) + ":" + std::to_string(hash_faces(F));
    const auto b = binding_cache().get<PickBinding>(
        key, X, [&] { return bind_pick(vertex_adjacency(static_cast<int>(X.rows()), F), X, *p); });
    Eigen::MatrixXd Y = X;
    for (size_t j = 0; j < b->vertices.size(); ++j) Y.row(b->vertices[j]) += b->weights[j] * p->delta.transpose();
    return Y;
  }
  if (const auto* p = std::get_if<PolylineSpec>(&e.params))
    return binding_cache()
        .get<PolylineBinding>(rest_key(e, {"posed"}), X, [&] { return bind_polyline(X, p->rest, p->options); })
        ->deform(p->posed);
  if (const auto* s = std::get_if<LatticeSpec>(&e.params)) {
    const Lattice L = s->fit_mesh ? fit_lattice(X, s->dims, s->interpolation, s->margin) : s->box;
    Eigen::MatrixXd P = s->has_points ? s->points : L.rest_points();
    if (parent) P = (*parent)(P);
    if (e.children.empty()) return cached_lattice_binding(e, X, L)->deform(P);
    const PointMap carry = [&e, &L, &P](const Eigen::MatrixXd& points) {
      return cached_lattice_binding(e, points, L)->deform(P);
    };
    return apply_children(e, X, F, carry);
  }
  const auto& s = std::get<CageSpec>(e.params);
  Eigen::MatrixXd posed = parent ? (*parent)(s.posed) : s.posed;
  if (e.children.empty()) return cached_cage_binding(e, s, X)->deform(posed);
  const PointMap carry = [&e, &s, &posed](const Eigen::MatrixXd& points) {
    return cached_cage_binding(e, s, points)->deform(posed);
  };
  return apply_children(e, X, F, carry);
}

json serialise(const Entry& e, bool enabled, const fs::path* relative_to) {
  json j = e.source;
  j["enabled"] = enabled;
  if (const auto* s = std::get_if<CageSpec>(&e.params)) {
    auto write_path = [&](const std::string& p) {
      if (!relative_to) return p;
      std::error_code ec;
      fs::path rel = fs::relative(p, *relative_to, ec);
      return ec || rel.empty() ? p : rel.string();
    };
    j["cage"] = write_path(s->cage_path);
    j["pose"] = write_path(s->pose_path);
  }
  if (!e.children.empty()) {
    json kids = json::array();
    for (size_t c = 0; c < e.children.size(); ++c) kids.push_back(serialise(*e.children[c], e.children_enabled[c], relative_to));
    j["children"] = kids;
  }
  return j;
}

}  // namespace

struct DeformerStack::Impl {
  std::string path;
  std::vector<std::shared_ptr<const Entry>> entries;
  std::vector<bool> enabled;
};

DeformerStack DeformerStack::parse(const std::string& text, const std::string& path) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {  // syntax errors, and numbers out of double range
    throw Error(path, std::string("malformed JSON: ") + e.what());
  }
  check_json_depth(doc, path);
  const fs::path base = fs::absolute(fs::path(path)).parent_path();
  DeformerStack stack;
  stack.impl = std::make_shared<Impl>();
  stack.impl->path = path;
  if (!doc.is_object() || !doc.contains("deformers") || !doc["deformers"].is_array())
    throw Error(path, "expected an object with a \"deformers\" array");
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (it.key() != "deformers" && it.key() != "version") throw Error(path, "unknown field '" + it.key() + "'");
  const json& list = doc["deformers"];
  for (size_t i = 0; i < list.size(); ++i) {
    try {
      bool on = true;
      stack.impl->entries.push_back(parse_entry(list[i], base, on, 0));
      stack.impl->enabled.push_back(on);
    } catch (const Error& e) {
      throw Error(path, label("deformer", i, list[i]) + ": " + e.what());
    }
  }
  return stack;
}

DeformerStack DeformerStack::load(const std::string& path) { return parse(read_file_bytes(path), path); }

Eigen::MatrixXd DeformerStack::apply(const Mesh& mesh) const { return apply(mesh.V, mesh.F); }

// Entries [0, end) in order, disabled ones skipped; errors and non-finite results name the deformer.
static Eigen::MatrixXd apply_entries(const DeformerStack::Impl& impl, const Eigen::MatrixXd& V, const Polygons& F,
                                     size_t end) {
  Eigen::MatrixXd X = V;
  for (size_t i = 0; i < end; ++i) {
    if (!impl.enabled[i]) continue;
    try {
      X = apply_entry(*impl.entries[i], X, F, nullptr);
    } catch (const Error& e) {
      throw Error(impl.path, label("deformer", i, impl.entries[i]->source) + ": " + e.what());
    }
    if (!X.allFinite())
      throw Error(impl.path, label("deformer", i, impl.entries[i]->source) + ": produced NaN or infinite positions");
  }
  return X;
}

Eigen::MatrixXd DeformerStack::apply(const Eigen::MatrixXd& V, const Polygons& F) const {
  return impl ? apply_entries(*impl, V, F, impl->entries.size()) : V;
}

std::optional<DeformerStack::LinearTail> DeformerStack::linear_tail(const Eigen::MatrixXd& V, const Polygons& F) const {
  const int last = last_enabled();
  if (last < 0) return std::nullopt;
  const Entry& tail = *impl->entries[static_cast<size_t>(last)];
  const auto* spec = std::get_if<LatticeSpec>(&tail.params);
  if (!spec || !tail.children.empty()) return std::nullopt;
  LinearTail out;
  out.input = apply_entries(*impl, V, F, static_cast<size_t>(last));
  const Lattice L = spec->fit_mesh ? fit_lattice(out.input, spec->dims, spec->interpolation, spec->margin) : spec->box;
  try {
    out.binding = cached_lattice_binding(tail, out.input, L, true);
  } catch (const Error& e) {
    throw Error(impl->path, label("deformer", static_cast<size_t>(last), tail.source) + ": " + e.what());
  }
  out.controls = out.binding->controls(spec->has_points ? spec->points : L.rest_points());
  return out;
}

int DeformerStack::size() const { return impl ? static_cast<int>(impl->entries.size()) : 0; }

static void check_index(int i, int n) {
  if (i < 0 || i >= n) throw Error("deformer " + std::to_string(i + 1) + " does not exist (the stack has " + std::to_string(n) + ")");
}

std::string DeformerStack::type(int i) const {
  check_index(i, size());
  return impl->entries[i]->type;
}

bool DeformerStack::enabled(int i) const {
  check_index(i, size());
  return impl->enabled[i];
}

int DeformerStack::last_enabled() const {
  for (int i = size() - 1; i >= 0; --i)
    if (impl->enabled[static_cast<size_t>(i)]) return i;
  return -1;
}

void DeformerStack::set_enabled(int i, bool on) {
  check_index(i, size());
  impl = std::make_shared<Impl>(*impl);
  impl->enabled[i] = on;
}

void DeformerStack::move(int from, int to) {
  check_index(from, size());
  check_index(to, size());
  impl = std::make_shared<Impl>(*impl);
  auto entry = impl->entries[from];
  const bool on = impl->enabled[from];
  impl->entries.erase(impl->entries.begin() + from);
  impl->enabled.erase(impl->enabled.begin() + from);
  impl->entries.insert(impl->entries.begin() + to, entry);
  impl->enabled.insert(impl->enabled.begin() + to, on);
}

void DeformerStack::remove(int i) {
  check_index(i, size());
  impl = std::make_shared<Impl>(*impl);
  impl->entries.erase(impl->entries.begin() + i);
  impl->enabled.erase(impl->enabled.begin() + i);
}

static std::string stack_text(const DeformerStack::Impl* impl, const fs::path* relative_to) {
  json doc;
  doc["version"] = 1;
  doc["deformers"] = json::array();
  if (impl)
    for (size_t i = 0; i < impl->entries.size(); ++i)
      doc["deformers"].push_back(serialise(*impl->entries[i], impl->enabled[i], relative_to));
  return doc.dump(2) + "\n";
}

std::string DeformerStack::to_json_text() const { return stack_text(impl.get(), nullptr); }

void DeformerStack::save(const std::string& path) const {
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  write_file_atomic(path, stack_text(impl.get(), &dir));
}

const std::string& DeformerStack::path() const {
  static const std::string none;
  return impl ? impl->path : none;
}

}  // namespace cw
