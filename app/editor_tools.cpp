// The editor's deformer tools: the stack panel (twist / taper / bend / lattice entries), pick-and-pull
// (CPU ray pick on the deformed mesh, falloff heatmap, drag = one undoable pull) and lattice point
// dragging. Every change goes through execute_stack -> SetStack, i.e. the one History.
#include <imgui.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "app/editor.h"
#include "app/editor_deformers.h"
#include "core/base/error.h"
#include "core/deformers/global_deformations.h"
#include "core/deformers/pick_and_pull.h"

namespace cw::app {

using json = nlohmann::json;

namespace {

glm::vec3 to_glm(const Eigen::Vector3d& v) { return {float(v.x()), float(v.y()), float(v.z())}; }

double number_or(const json& entry, const char* key, double fallback) {
  auto it = entry.find(key);
  return it != entry.end() && it->is_number() ? it->get<double>() : fallback;
}

// Möller–Trumbore; t along the ray, or -1 when the triangle is missed.
float ray_triangle(const Ray& ray, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  const glm::vec3 e1 = b - a, e2 = c - a;
  const glm::vec3 p = glm::cross(ray.direction, e2);
  const float det = glm::dot(e1, p);
  if (std::abs(det) < 1e-12f) return -1.0f;
  const float inv = 1.0f / det;
  const glm::vec3 s = ray.origin - a;
  const float u = glm::dot(s, p) * inv;
  if (u < 0.0f || u > 1.0f) return -1.0f;
  const glm::vec3 q = glm::cross(s, e1);
  const float v = glm::dot(ray.direction, q) * inv;
  if (v < 0.0f || u + v > 1.0f) return -1.0f;
  const float t = glm::dot(e2, q) * inv;
  return t > 0.0f ? t : -1.0f;
}

}  // namespace

// ---- actions ----

void Editor::execute_stack(std::shared_ptr<const DeformerStack> stack, const std::string& name,
                           const std::string& kind, bool mergeable) {
  execute(make_set_stack(scene_, std::move(stack), name, kind), mergeable);
  apply_stack_ = true;
}

int Editor::pick_mesh_vertex(float x, float y) const {
  if (!scene_.mesh || !in_view(x, y)) return -1;
  const Eigen::MatrixXd V = current_positions();
  const glm::vec2 p = to_view(x, y);
  const Ray ray = camera_.pixel_ray(p.x, p.y, view_w_, view_h_);
  float best_t = 1e30f;
  int best = -1;
  for (const auto& face : scene_.mesh->F) {
    if (face.size() < 3) continue;
    const glm::vec3 a = to_glm(V.row(face[0]).transpose());
    for (size_t k = 1; k + 1 < face.size(); ++k) {
      const glm::vec3 b = to_glm(V.row(face[k]).transpose()), c = to_glm(V.row(face[k + 1]).transpose());
      const float t = ray_triangle(ray, a, b, c);
      if (t < 0.0f || t >= best_t) continue;
      best_t = t;
      const glm::vec3 hit = ray.origin + t * ray.direction;
      float nearest = 1e30f;
      for (int v : face) {  // the face corner nearest the hit point
        const float d = glm::length(to_glm(V.row(v).transpose()) - hit);
        if (d < nearest) {
          nearest = d;
          best = v;
        }
      }
    }
  }
  return best;
}

void Editor::pick_vertex(int vertex) {
  if (vertex < 0 || vertex >= scene_.mesh->num_vertices())
    throw Error("pick: mesh vertex " + std::to_string(vertex) + " does not exist (the mesh has " +
                std::to_string(scene_.mesh->num_vertices()) + " vertices)");
  pick_vertex_ = vertex;
  pull_entry_ = -1;
}

void Editor::set_falloff(int rings, double exponent) {
  if (rings < 0 || rings > 1000) throw Error("falloff: n (rings) must be between 0 and 1000");
  if (!std::isfinite(exponent)) throw Error("falloff: k must be a finite number");
  pick_rings_ = rings;
  pick_exponent_ = float(exponent);
  if (pull_entry_ >= 0 && scene_.stack && pull_entry_ < scene_.stack->size()) {  // wheel during a drag
    execute_stack(set_param(scene_, pull_entry_, "n", rings), "Pull vertex " + std::to_string(pick_vertex_), "pull",
                  true);
    execute_stack(set_param(scene_, pull_entry_, "k", exponent), "Pull vertex " + std::to_string(pick_vertex_),
                  "pull", true);
  }
}

void Editor::pull(const Eigen::Vector3d& delta, bool continuing) {
  if (pick_vertex_ < 0) throw Error("pull: no vertex picked (use pick VERTEX or click the mesh in Pull mode)");
  const std::string name = "Pull vertex " + std::to_string(pick_vertex_);
  if (!continuing || pull_entry_ < 0 || !scene_.stack || pull_entry_ >= scene_.stack->size()) {
    json params = {{"vertex", pick_vertex_}, {"n", pick_rings_}, {"k", double(pick_exponent_)},
                   {"delta", point_json(delta)}};
    if (pick_euclidean_) {
      params["mode"] = "euclidean";
      params["radius"] = pick_radius_ > 0 ? double(pick_radius_) : 0.1 * bbox_diagonal(scene_.mesh->V);
    }
    history_.close_merge();  // a new pull is a new undo step
    execute_stack(add_deformer(scene_, "pick", params), name, "pull", true);
    pull_entry_ = scene_.stack->size() - 1;
    pull_total_ = delta;
  } else {
    pull_total_ += delta;
    execute_stack(set_param(scene_, pull_entry_, "delta", point_json(pull_total_)), name, "pull", true);
  }
}

void Editor::move_lattice_point(int entry, int point, const Eigen::Vector3d& delta, bool mergeable) {
  execute_stack(cw::app::move_lattice_point(scene_, entry, point, delta), "Move lattice point " + std::to_string(point),
                mergeable ? "lattice-point" : "", mergeable);
}

Eigen::VectorXd Editor::falloff_values() const {
  const int nv = scene_.mesh->num_vertices();
  Eigen::VectorXd values = Eigen::VectorXd::Zero(nv);
  if (pick_vertex_ < 0 || pick_vertex_ >= nv) return values;
  const VertexAdjacency adjacency = vertex_adjacency(nv, scene_.mesh->F);
  Pick pick;
  pick.vertex = pick_vertex_;
  pick.n = pick_rings_;
  pick.k = pick_exponent_;
  pick.mode = pick_euclidean_ ? PickMode::Euclidean : PickMode::Rings;
  pick.radius = pick_radius_ > 0 ? double(pick_radius_) : 0.1 * bbox_diagonal(scene_.mesh->V);
  const PickBinding b = bind_pick(adjacency, current_positions(), pick);
  for (size_t j = 0; j < b.vertices.size(); ++j) values[b.vertices[j]] = b.weights[j];
  return values;
}

bool Editor::lattice_points(int entry, Eigen::MatrixXd& points, std::array<int, 3>& dims) const {
  if (!scene_.stack || entry < 0 || entry >= scene_.stack->size()) return false;
  const std::string type = scene_.stack->type(entry);
  if (type != "lattice" && type != "polyline") return false;
  try {
    const json document = stack_document(scene_);
    points = control_points_of_entry(document["deformers"][size_t(entry)], type, &dims);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

int Editor::pick_lattice_point(float x, float y) const {
  Eigen::MatrixXd P;
  std::array<int, 3> dims{};
  if (!lattice_points(lattice_entry_, P, dims) || !in_view(x, y)) return -1;
  const glm::vec2 p = to_view(x, y);
  const float radius = 9.0f * ui_scale_;
  int best = -1;
  float best_depth = 2.0f;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    bool front = false;
    const glm::vec3 s = camera_.project(to_glm(P.row(i).transpose()), view_w_, view_h_, &front);
    if (!front || std::hypot(s.x - p.x, s.y - p.y) > radius || s.z >= best_depth) continue;
    best_depth = s.z;
    best = int(i);
  }
  return best;
}

// ---- panels ----

void Editor::draw_pick_panel() {
  if (!ImGui::CollapsingHeader("Tools", ImGuiTreeNodeFlags_DefaultOpen)) return;
  int tool = int(tool_);
  // Radio buttons flow onto a new line when the panel is too narrow for the next one.
  auto next = [](const char* label) {
    const ImGuiStyle& st = ImGui::GetStyle();
    const float width = ImGui::GetFrameHeight() + st.ItemInnerSpacing.x + ImGui::CalcTextSize(label).x;
    ImGui::SameLine();
    if (ImGui::GetContentRegionAvail().x < width) ImGui::NewLine();
  };
  // Cage and Skin are the two control sources; only one is there to edit (app/editor_skin.h).
  ImGui::BeginDisabled(skin_.present());
  ImGui::RadioButton("Cage", &tool, int(Tool::Cage));
  ImGui::EndDisabled();
  next("Skin");
  ImGui::BeginDisabled(!skin_.present());
  ImGui::RadioButton("Skin", &tool, int(Tool::Skin));
  ImGui::EndDisabled();
  next("Pick & pull");
  ImGui::RadioButton("Pick & pull", &tool, int(Tool::Pull));
  next("Points");
  ImGui::BeginDisabled(lattice_entry_ < 0);
  ImGui::RadioButton("Points", &tool, int(Tool::Lattice));  // lattice or polyline points
  ImGui::EndDisabled();
  if (tool != int(tool_)) {
    tool_ = Tool(tool);
    shown_falloff_key_.clear();
  }
  tools_.at(tool_)->panel();
}

void Editor::draw_deformer_panel() {
  if (!ImGui::CollapsingHeader("Deformers", ImGuiTreeNodeFlags_DefaultOpen)) return;
  draw_add_deformer_buttons();
  if (!scene_.stack || scene_.stack->size() == 0) {
    ImGui::TextDisabled("Applied in order after the cage");
    return;
  }
  json document;
  try {
    document = stack_document(scene_);
  } catch (const std::exception& e) {
    ImGui::TextWrapped("%s", e.what());
    return;
  }
  const int count = scene_.stack->size();
  int act_up = -1, act_down = -1, act_remove = -1;
  for (int i = 0; i < count; ++i) {
    const json& e = document["deformers"][size_t(i)];
    const std::string type = e.value("type", "?");
    ImGui::PushID(i);
    bool on = scene_.stack->enabled(i);
    if (ImGui::Checkbox("##on", &on))
      attempt([&] { execute_stack(cw::app::set_enabled(scene_, i, on), (on ? "Enable " : "Disable ") + type); });
    ImGui::SameLine();
    const bool open = ImGui::TreeNodeEx("entry", ImGuiTreeNodeFlags_DefaultOpen | ImGuiTreeNodeFlags_AllowItemOverlap,
                                        "%d  %s", i, type.c_str());
    ImGui::SameLine(ImGui::GetContentRegionMax().x - 3 * ImGui::GetFrameHeight() - 8 * ui_scale_);
    ImGui::BeginDisabled(i == 0);
    if (ImGui::ArrowButton("up", ImGuiDir_Up)) act_up = i;
    ImGui::EndDisabled();
    ImGui::SameLine(0, 2);
    ImGui::BeginDisabled(i + 1 == count);
    if (ImGui::ArrowButton("down", ImGuiDir_Down)) act_down = i;
    ImGui::EndDisabled();
    ImGui::SameLine(0, 2);
    if (ImGui::Button("x", ImVec2(ImGui::GetFrameHeight(), 0))) act_remove = i;
    if (open) {
      draw_deformer_params(i, e, type);
      ImGui::TreePop();
    }
    ImGui::PopID();
  }
  if (act_up >= 0) attempt([&] { execute_stack(move_deformer(scene_, act_up, act_up - 1), "Move deformer up"); });
  if (act_down >= 0)
    attempt([&] { execute_stack(move_deformer(scene_, act_down, act_down + 1), "Move deformer down"); });
  if (act_remove >= 0) attempt([&] {
      execute_stack(remove_deformer(scene_, act_remove), "Remove " + scene_.stack->type(act_remove));
      if (lattice_entry_ == act_remove) lattice_entry_ = -1, tool_ = tool_ == Tool::Lattice ? Tool::Cage : tool_;
    });
}

// The buttons that append a twist, taper, bend, polyline or (via a popup: dims and basis) fitted lattice.
void Editor::draw_add_deformer_buttons() {
  const float w = (ImGui::GetContentRegionAvail().x - 3 * ImGui::GetStyle().ItemSpacing.x) / 4;
  for (const char* type : {"twist", "taper", "bend"}) {
    const std::string label = std::string("+ ") + type;
    if (ImGui::Button(label.c_str(), ImVec2(w, 0)))
      attempt([&] { execute_stack(add_deformer(scene_, type), std::string("Add ") + type); });
    ImGui::SameLine();
  }
  if (ImGui::Button("+ lattice", ImVec2(w, 0))) ImGui::OpenPopup("new-lattice");
  if (ImGui::Button("+ polyline", ImVec2(w, 0)))
    attempt([&] {
      execute_stack(add_deformer(scene_, "polyline"), "Add polyline");
      lattice_entry_ = scene_.stack->size() - 1;  // its points are dragged like lattice points
      tool_ = Tool::Lattice;
    });
  if (ImGui::BeginPopup("new-lattice")) {
    static int dims[3] = {4, 4, 4};
    static int interpolation = 0;
    ImGui::SetNextItemWidth(160 * ui_scale_);
    ImGui::InputInt3("dims", dims);
    for (int& d : dims) d = std::clamp(d, 2, 16);
    ImGui::SetNextItemWidth(160 * ui_scale_);
    ImGui::Combo("basis", &interpolation, "trilinear\0bernstein\0bspline\0");
    if (ImGui::Button("Create fitted lattice")) {
      attempt([&] {
        const char* names[] = {"trilinear", "bernstein", "bspline"};
        json params = {{"dims", {dims[0], dims[1], dims[2]}}, {"interpolation", names[interpolation]}};
        execute_stack(add_deformer(scene_, "lattice", params), "Add lattice");
        lattice_entry_ = scene_.stack->size() - 1;
        tool_ = Tool::Lattice;
      });
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }
}

// The parameters of stack entry i (JSON e, type `type`): sliders that can be keyed at the current time,
// and for lattices and polylines, point editing.
void Editor::draw_deformer_params(int i, const json& e, const std::string& type) {
  auto edit = [&](const char* key, const json& value) {
    attempt([&] {
      execute_stack(set_param(scene_, i, key, value), type + " " + key,
                    "param:" + std::to_string(i) + ":" + key, true);
    });
  };
  auto slider = [&](const char* key, const char* label, double fallback, float lo, float hi) {
    float v = float(number_or(e, key, fallback));
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderFloat((std::string("##") + key).c_str(), &v, lo, hi, label)) edit(key, double(v));
    if (ImGui::IsItemDeactivated()) history_.close_merge();
    if (ImGui::IsItemClicked(ImGuiMouseButton_Right))  // key this parameter at the current time
      attempt([&] { key_param(i, key, scene_.timeline.time); });
    if (ImGui::IsItemHovered() && !ImGui::IsItemActive()) ImGui::SetTooltip("Right-click: key at t");
  };
  const double diag = std::max(bbox_diagonal(scene_.mesh->V), 1e-6);
  if (type == "twist" || type == "taper" || type == "bend") {
    int axis = int(parse_axis(e.value("axis", "z")));
    ImGui::AlignTextToFramePadding();
    ImGui::TextDisabled("axis");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(52 * ui_scale_);
    if (ImGui::Combo("##axis", &axis, "x\0y\0z\0")) edit("axis", axis_name(Axis(axis)));
    ImGui::SameLine();
    ImGui::TextDisabled("origin");
    Eigen::Vector3d o = Eigen::Vector3d::Zero();
    if (e.contains("origin"))
      for (int a = 0; a < 3; ++a) o[a] = e["origin"][size_t(a)].get<double>();
    float of[3] = {float(o.x()), float(o.y()), float(o.z())};
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    if (ImGui::DragFloat3("##origin", of, float(0.002 * diag), 0, 0, "%.2f"))
      edit("origin", json::array({of[0], of[1], of[2]}));
    if (ImGui::IsItemDeactivated()) history_.close_merge();
  }
  if (type == "twist") {
    slider("k", "k = %.3f rad/unit", 0.0, float(-12.0 / diag), float(12.0 / diag));
  } else if (type == "taper") {
    const char* profiles[] = {"slide", "linear", "quadratic"};
    const std::string profile = e.value("profile", "slide");
    int p = int(std::find(profiles, profiles + 3, profile) - profiles);
    ImGui::SetNextItemWidth(-1);
    if (ImGui::Combo("##profile", &p, "slide\0linear\0quadratic\0")) edit("profile", profiles[p]);
    if (profile != "slide") {
      slider("s0", "s0 = %.2f", 1.0, 0.0f, 3.0f);
      slider("s1", "s1 = %.2f", 0.0, 0.0f, 3.0f);
    }
  } else if (type == "bend") {
    slider("z_min", "z_min = %.3f", 0.0, float(-diag), float(diag));
    slider("z_max", "z_max = %.3f", 1.0, float(-diag), float(diag));
    slider("y0", "y0 = %.3f", 0.0, float(-2 * diag), float(2 * diag));
    slider("rate", "rate = %.3f", 1.0, float(-10.0 / diag), float(10.0 / diag));
    bool smooth = e.value("smooth_tail", false);
    if (ImGui::Checkbox("smooth tail", &smooth)) edit("smooth_tail", smooth);
  } else if (type == "lattice") {
    ImGui::TextDisabled("%d x %d x %d, %s", e["dims"][0].get<int>(), e["dims"][1].get<int>(),
                        e["dims"][2].get<int>(), e.value("interpolation", "trilinear").c_str());
    const bool editing = lattice_entry_ == i && tool_ == Tool::Lattice;
    if (ImGui::Button(editing ? "Editing points" : "Edit points")) {
      lattice_entry_ = i;
      tool_ = Tool::Lattice;
    }
    ImGui::SameLine();
    if (ImGui::Button("Key points"))  // the timeline interpolates the points between keys
      attempt([&] { key_param(i, "points", scene_.timeline.time); });
    ImGui::SameLine();
    if (ImGui::Button("Reset points"))
      attempt([&] {
        const Lattice lattice = lattice_of_entry(e, "lattice");
        execute_stack(set_param(scene_, i, "points", points_json(lattice.rest_points())), "Reset lattice");
      });
  } else if (type == "polyline") {
    ImGui::TextDisabled("%d points, blend %.2f", int(e["posed"].size()), number_or(e, "blend", 0.25));
    const bool editing = lattice_entry_ == i && tool_ == Tool::Lattice;
    if (ImGui::Button(editing ? "Editing points" : "Edit points")) {
      lattice_entry_ = i;
      tool_ = Tool::Lattice;
    }
    ImGui::SameLine();
    if (ImGui::Button("Key points")) attempt([&] { key_param(i, "posed", scene_.timeline.time); });
    ImGui::SameLine();
    if (ImGui::Button("Reset points"))
      attempt([&] { execute_stack(set_param(scene_, i, "posed", e["rest"]), "Reset polyline"); });
  } else if (type == "pick") {
    ImGui::TextDisabled("vertex %d, n %d, k %.2f", e.value("vertex", 0), e.value("n", 4), number_or(e, "k", 1.0));
  }
}
// ---- scripts ----

void Editor::run_deformer_script_command(const ScriptCommand& c) {
  const std::string& v = c.verb;
  const auto& n = c.numbers;
  std::istringstream words(c.text);
  std::vector<std::string> args;
  for (std::string w; words >> w;) args.push_back(w);
  auto stack_size = [&] { return scene_.stack ? scene_.stack->size() : 0; };
  if (v == "add-deformer") {
    json params = json::object();
    for (size_t k = 1; k < args.size(); ++k) {
      const auto eq = args[k].find('=');
      if (eq == std::string::npos || eq == 0) throw Error("add-deformer: expected key=value, got '" + args[k] + "'");
      params[args[k].substr(0, eq)] = parse_param_value(args[k].substr(eq + 1));
    }
    execute_stack(add_deformer(scene_, args.at(0), params), "Add " + args[0]);
    if (args[0] == "lattice" || args[0] == "polyline") {  // its points are dragged with the Points tool
      lattice_entry_ = stack_size() - 1;
      tool_ = Tool::Lattice;
    }
  } else if (v == "set-param") {
    if (args.size() != 3) throw Error("set-param: expected INDEX KEY VALUE");
    char* end = nullptr;
    const long index = std::strtol(args[0].c_str(), &end, 10);
    if (!end || *end) throw Error("set-param: '" + args[0] + "' is not a deformer index");
    execute_stack(set_param(scene_, int(index), args[1], parse_param_value(args[2])), "Set " + args[1]);
  } else if (v == "toggle-deformer") {
    const int i = int(n[0]);
    if (i >= stack_size()) throw Error("toggle-deformer: deformer " + std::to_string(i) + " does not exist");
    execute_stack(cw::app::set_enabled(scene_, i, !scene_.stack->enabled(i)), "Toggle deformer");
  } else if (v == "move-deformer") {
    execute_stack(move_deformer(scene_, int(n[0]), int(n[1])), "Move deformer");
  } else if (v == "remove-deformer") {
    execute_stack(remove_deformer(scene_, int(n[0])), "Remove deformer");
  } else if (v == "expect-deformers") {
    if (stack_size() != int(n[0]))
      throw Error("expected " + std::to_string(int(n[0])) + " deformers, have " + std::to_string(stack_size()));
  } else if (v == "tool") {
    if (c.text == "cage") {
      if (skin_.present()) throw Error("tool cage: the skeleton drives the mesh (remove-skeleton first)");
      tool_ = Tool::Cage;
    } else if (c.text == "skin") {
      if (!skin_.present()) throw Error("tool skin: create a bone chain first (bone-chain N)");
      tool_ = Tool::Skin;
    }
    else if (c.text == "pull") tool_ = Tool::Pull;
    else if (c.text == "lattice") {
      if (lattice_entry_ < 0) throw Error("tool lattice: create a lattice first (add-deformer lattice)");
      tool_ = Tool::Lattice;
    } else {
      throw Error("tool: expected cage, skin, pull or lattice");
    }
  } else if (v == "pick") {
    tool_ = Tool::Pull;
    pick_vertex(int(n[0]));
  } else if (v == "pick-at") {
    tool_ = Tool::Pull;
    const int hit = pick_mesh_vertex(float(n[0]), float(n[1]));
    if (hit < 0) throw Error("pick-at: no mesh under pixel (" + std::to_string(n[0]) + ", " + std::to_string(n[1]) + ")");
    pick_vertex(hit);
  } else if (v == "pull") {
    const Eigen::Vector3d step = Eigen::Vector3d(n[0], n[1], n[2]) / 4.0;
    pull_entry_ = -1;
    for (int k = 0; k < 4; ++k) pull(step, k > 0);  // merged steps, like a mouse drag
    history_.close_merge();
    pull_entry_ = -1;
    show_info(history_.undo_name());
  } else if (v == "set-falloff") {
    set_falloff(int(n[0]), n[1]);
  } else if (v == "falloff-euclidean") {
    pick_euclidean_ = n[0] > 0;
    pick_radius_ = float(n[0]);
  } else if (v == "move-lattice-point") {
    const int entry = n.size() > 4 ? int(n[0]) : lattice_entry_;
    const size_t o = n.size() > 4 ? 1 : 0;
    if (entry < 0) throw Error("move-lattice-point: no lattice or polyline (add-deformer lattice|polyline)");
    const Eigen::Vector3d step = Eigen::Vector3d(n[o + 1], n[o + 2], n[o + 3]) / 4.0;
    lattice_point_ = int(n[o]);
    for (int k = 0; k < 4; ++k) move_lattice_point(entry, int(n[o]), step, true);
    history_.close_merge();
  } else {
    throw Error("command '" + v + "' is not implemented");
  }
}

}  // namespace cw::app
