#include "app/editor_deformers.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "core/base/error.h"
#include "core/deformers/global_deformations.h"
#include "core/geometry/mesh.h"

namespace cw::app {

using json = nlohmann::json;

Eigen::MatrixXd points_of_json(const json& list, const std::string& what) {
  if (!list.is_array()) throw Error(what + " is not a list of [x, y, z] points");
  Eigen::MatrixXd P(Eigen::Index(list.size()), 3);
  for (size_t i = 0; i < list.size(); ++i) {
    const json& p = list[i];
    if (!p.is_array() || p.size() != 3) throw Error(what + " is not a list of [x, y, z] points");
    for (int a = 0; a < 3; ++a) P(Eigen::Index(i), a) = p[size_t(a)].get<double>();
  }
  return P;
}

namespace {

json& entry_at(json& document, int index) {
  json& list = document["deformers"];
  if (index < 0 || index >= int(list.size()))
    throw Error("deformer " + std::to_string(index) + " does not exist (the stack has " +
                std::to_string(list.size()) + " deformers)");
  return list[size_t(index)];
}

// Positions entering a new entry appended at the end: the stack input through the current stack.
Eigen::MatrixXd end_of_stack_positions(const Scene& scene) {
  Eigen::MatrixXd V = stack_input_positions(scene);
  if (scene.stack && scene.stack->size() > 0) V = scene.stack->apply(V, scene.mesh->F);
  return V;
}

int axis_index(const json& params) {
  if (!params.contains("axis")) return 2;
  if (!params["axis"].is_string()) throw Error("axis: expected x, y or z");
  return int(parse_axis(params["axis"].get<std::string>()));
}

// Parses without evaluating on the mesh (parse itself checks point counts, finite numbers and
// polyline poses).
std::shared_ptr<const DeformerStack> parse_document(const Scene& scene, const json& document) {
  const std::string anchor = scene.path.empty() ? scene.mesh_file : scene.path;
  return std::make_shared<const DeformerStack>(DeformerStack::parse(document.dump(), anchor));
}

}  // namespace

json stack_document(const Scene& scene) {
  if (!scene.stack) return json{{"version", 1}, {"deformers", json::array()}};
  return json::parse(scene.stack->to_json_text());
}

Eigen::MatrixXd stack_input_positions(const Scene& scene) {
  if (!scene.mesh) throw Error("the scene has no mesh");
  return scene.deformed_vertices();
}

std::shared_ptr<const DeformerStack> stack_from_document(const Scene& scene, const json& document) {
  auto stack = parse_document(scene, document);
  // Parameters that only the mesh can check (a pick's vertex, a lattice's size) fail here, not later.
  (void)stack->apply(stack_input_positions(scene), scene.mesh->F);
  return stack;
}

std::shared_ptr<const DeformerStack> add_deformer(const Scene& scene, const std::string& type, const json& params) {
  if (!params.is_object()) throw Error("add-deformer: parameters must be key=value pairs");
  const Eigen::MatrixXd V = end_of_stack_positions(scene);
  const Eigen::Vector3d lo = bbox_min(V), hi = bbox_max(V);
  const Eigen::Vector3d centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  json entry = {{"type", type}};
  if (type == "twist" || type == "taper" || type == "bend") {
    const int axis = axis_index(params);
    entry["axis"] = axis_name(Axis(axis));
    entry["origin"] = point_json(centre);
    if (type == "twist") {
      entry["k"] = 0.0;
    } else if (type == "taper") {
      entry["profile"] = "linear";
      entry["s0"] = 1.0;
      entry["s1"] = 0.5;
    } else {
      // Bend the upper half about a centre below the object, length-preserving on the axis.
      const double along = std::max(half[axis], 1e-6);
      const double across = std::max(half[(axis + 2) % 3], 1e-3 * along);
      entry["z_min"] = 0.0;
      entry["z_max"] = along;
      entry["y0"] = -3.0 * across;
      entry["rate"] = 1.0 / (3.0 * across);
    }
  } else if (type == "lattice") {
    std::array<int, 3> dims{4, 4, 4};
    if (params.contains("dims")) {
      const json& d = params["dims"];
      if (!d.is_array() || d.size() != 3) throw Error("lattice dims: expected three counts, e.g. dims=4,4,4");
      for (int a = 0; a < 3; ++a) {
        if (!d[size_t(a)].is_number()) throw Error("lattice dims: expected numbers");
        dims[size_t(a)] = int(d[size_t(a)].get<double>());
      }
    }
    LatticeInterpolation interpolation = LatticeInterpolation::Trilinear;
    if (params.contains("interpolation"))
      interpolation = parse_lattice_interpolation(params["interpolation"].get<std::string>());
    const Lattice lattice = fit_lattice(V, dims, interpolation, 0.05);
    lattice.validate();
    entry["dims"] = json::array({dims[0], dims[1], dims[2]});
    entry["interpolation"] = lattice_interpolation_name(interpolation);
    entry["fit"] = "box";
    entry["origin"] = point_json(lattice.origin);
    entry["size"] = point_json(lattice.size);
    entry["points"] = points_json(lattice.rest_points());
  } else if (type == "polyline") {
    // A straight polyline through the middle of the mesh along its longest side, `count` points
    // (default 5), posed = rest; dragging its points bends the mesh.
    int count = 5;
    if (params.contains("count")) {
      if (!params["count"].is_number()) throw Error("polyline count: expected a number");
      count = int(params["count"].get<double>());
    }
    if (count < 2 || count > 64) throw Error("polyline count must be 2 to 64, got " + std::to_string(count));
    const int axis = longest_axis_segment(V).axis;
    json rest = json::array();
    for (int i = 0; i < count; ++i) {
      Eigen::Vector3d p = centre;
      p[axis] = lo[axis] + (hi[axis] - lo[axis]) * i / (count - 1);
      rest.push_back(point_json(p));
    }
    entry["rest"] = rest;
    entry["posed"] = rest;
  } else if (type == "pick") {
    entry["vertex"] = 0;
    entry["n"] = 4;
    entry["k"] = 1.0;
    entry["delta"] = point_json(Eigen::Vector3d::Zero());
  } else {
    throw Error("add-deformer: unknown type '" + type + "' (twist, taper, bend, lattice, polyline, pick)");
  }
  for (auto it = params.begin(); it != params.end(); ++it) {
    if (type == "lattice" && (it.key() == "dims" || it.key() == "interpolation")) continue;
    if (type == "polyline" && it.key() == "count") continue;
    entry[it.key()] = it.value();
  }
  json document = stack_document(scene);
  document["deformers"].push_back(entry);
  return stack_from_document(scene, document);
}

std::shared_ptr<const DeformerStack> set_param(const Scene& scene, int index, const std::string& key,
                                               const json& value) {
  if (key == "type") throw Error("set-param: the type of a deformer cannot change (remove it and add another)");
  json document = stack_document(scene);
  json& entry = entry_at(document, index);
  if (value.is_null()) entry.erase(key);
  else entry[key] = value;
  return stack_from_document(scene, document);
}

std::shared_ptr<const DeformerStack> set_enabled(const Scene& scene, int index, bool enabled) {
  json document = stack_document(scene);
  entry_at(document, index)["enabled"] = enabled;
  return stack_from_document(scene, document);
}

std::shared_ptr<const DeformerStack> move_deformer(const Scene& scene, int from, int to) {
  json document = stack_document(scene);
  json& list = document["deformers"];
  entry_at(document, from);
  entry_at(document, to);
  json entry = list[size_t(from)];
  list.erase(list.begin() + from);
  list.insert(list.begin() + to, entry);
  return stack_from_document(scene, document);
}

std::shared_ptr<const DeformerStack> remove_deformer(const Scene& scene, int index) {
  json document = stack_document(scene);
  entry_at(document, index);
  document["deformers"].erase(document["deformers"].begin() + index);
  return stack_from_document(scene, document);
}

json parse_param_value(const std::string& text) {
  if (text == "true") return true;
  if (text == "false") return false;
  auto number = [](const std::string& word, double& value) {
    char* end = nullptr;
    value = std::strtod(word.c_str(), &end);
    return end && *end == '\0' && end != word.c_str() && std::isfinite(value);
  };
  double v = 0;
  if (number(text, v)) return v;
  if (text.find(',') != std::string::npos) {
    json list = json::array();
    std::stringstream parts(text);
    for (std::string part; std::getline(parts, part, ',');) {
      if (!number(part, v)) throw Error("'" + text + "': expected numbers separated by commas");
      list.push_back(v);
    }
    return list;
  }
  return text;
}

Lattice lattice_of_entry(const json& entry, const std::string& where) {
  if (entry.value("type", "") != "lattice" || entry.value("fit", "mesh") != "box")
    throw Error(where, "not a lattice placed by the editor (\"fit\": \"box\")");
  Lattice lattice;
  for (int a = 0; a < 3; ++a) {
    lattice.dims[size_t(a)] = entry["dims"][size_t(a)].get<int>();
    lattice.origin[a] = entry["origin"][size_t(a)].get<double>();
    lattice.size[a] = entry["size"][size_t(a)].get<double>();
  }
  if (entry.contains("rotation") || entry.contains("orientation"))
    throw Error(where, "rotated lattices are not editable in the editor");
  lattice.interpolation = parse_lattice_interpolation(entry.value("interpolation", "trilinear"));
  return lattice;
}

Eigen::MatrixXd lattice_points_of_entry(const json& entry, const Lattice& lattice) {
  if (!entry.contains("points")) return lattice.rest_points();
  return points_of_json(entry["points"], "lattice \"points\"");
}

Eigen::MatrixXd control_points_of_entry(const json& entry, const std::string& where, std::array<int, 3>* dims) {
  if (entry.value("type", "") == "polyline") {
    const Eigen::MatrixXd P = points_of_json(entry.at("posed"), where + " \"posed\"");
    if (dims) *dims = {1, 1, int(P.rows())};  // a chain
    return P;
  }
  const Lattice lattice = lattice_of_entry(entry, where);
  if (dims) *dims = lattice.dims;
  return lattice_points_of_entry(entry, lattice);
}

std::shared_ptr<const DeformerStack> move_lattice_point(const Scene& scene, int index, int point,
                                                        const Eigen::Vector3d& delta) {
  json document = stack_document(scene);
  json& entry = entry_at(document, index);
  const bool polyline = entry.value("type", "") == "polyline";
  Eigen::MatrixXd P = control_points_of_entry(entry, "deformer " + std::to_string(index), nullptr);
  if (point < 0 || point >= P.rows())
    throw Error(std::string(polyline ? "polyline" : "lattice") + " point " + std::to_string(point) +
                " does not exist (it has " + std::to_string(P.rows()) + " points)");
  P.row(point) += delta.transpose();
  entry[polyline ? "posed" : "points"] = points_json(P);
  // Moving a point changes nothing only the mesh can check, so a drag step is not evaluated here
  // (the view evaluates it once, on the GPU for a lattice tail).
  return parse_document(scene, document);
}

}  // namespace cw::app
