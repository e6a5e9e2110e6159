#include "core/io/mtl_io.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/base/error.h"
#include "core/io/obj_io.h"

namespace cw {

namespace {

std::string trimmed(const std::string& s) {
  const size_t first = s.find_first_not_of(" \t\r\f\v");
  if (first == std::string::npos) return "";
  return s.substr(first, s.find_last_not_of(" \t\r\f\v") - first + 1);
}

bool parse_number(const std::string& token, double& value) {
  if (token.empty()) return false;
  char* end = nullptr;
  value = std::strtod(token.c_str(), &end);
  return end == token.c_str() + token.size() && std::isfinite(value);
}

// The file name of a map_* statement: options (-o u v w, -s ..., -bm 1, -clamp on, ...) skipped.
std::string texture_file(const std::string& rest) {
  std::istringstream in(rest);
  std::vector<std::string> tokens;
  for (std::string t; in >> t;) tokens.push_back(t);
  size_t i = 0;
  while (i < tokens.size() && tokens[i].size() > 1 && tokens[i][0] == '-') {
    const std::string option = tokens[i++];
    if (option == "-o" || option == "-s" || option == "-t") {  // up to three numbers
      double x;
      for (int k = 0; k < 3 && i < tokens.size() && parse_number(tokens[i], x); ++k) ++i;
    } else if (option == "-mm") {
      i += 2;
    } else {
      ++i;  // -blendu on, -blendv on, -bm 1, -boost 1, -cc on, -clamp on, -imfchan r, -texres 512, -type sphere
    }
  }
  std::string name;
  for (; i < tokens.size(); ++i) name += (name.empty() ? "" : " ") + tokens[i];
  std::replace(name.begin(), name.end(), '\\', '/');
  return name;
}

}  // namespace

PbrMaterial mtl_to_pbr(const MtlMaterial& m) {
  PbrMaterial p;
  p.textured = !m.texture.empty();
  const Eigen::Vector3d colour = p.textured ? Eigen::Vector3d(Eigen::Vector3d::Ones()) : Eigen::Vector3d(m.Kd.cwiseMax(0.0).cwiseMin(1.0));
  p.base_color << colour, std::clamp(m.d, 0.0, 1.0);
  p.metallic = m.Pm >= 0 ? std::min(m.Pm, 1.0) : 0.0;
  if (m.Pr >= 0) p.roughness = std::min(m.Pr, 1.0);
  else if (m.Ns >= 0) p.roughness = std::clamp(1.0 - std::sqrt(std::min(m.Ns, 1000.0) / 1000.0), 0.0, 1.0);
  p.has_specular = m.has_Ks;
  if (m.has_Ks) p.specular_color = m.Ks.cwiseMax(0.0).cwiseMin(1.0);
  return p;
}

std::vector<MtlMaterial> parse_mtl(const std::string& text, const std::string& path,
                                   std::vector<std::string>& warnings) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::vector<MtlMaterial> out;
  std::istringstream lines(text);
  int line_number = 0;
  bool have_d = false;
  for (std::string line; std::getline(lines, line);) {
    ++line_number;
    std::istringstream in(line);
    std::string key;
    if (!(in >> key) || key[0] == '#') continue;
    std::string rest;
    std::getline(in, rest);
    rest = trimmed(rest);
    auto warn = [&](const std::string& problem) {
      warnings.push_back(path + ":" + std::to_string(line_number) + ": " + problem);
    };
    if (key == "newmtl") {
      out.emplace_back();
      out.back().name = rest;
      have_d = false;
      continue;
    }
    if (out.empty()) {
      if (key == "Kd" || key == "d" || key == "Tr" || key == "Ns" || key == "Ks" || key == "map_Kd")
        warn("'" + key + "' before any 'newmtl' is ignored");
      continue;
    }
    MtlMaterial& m = out.back();
    auto numbers = [&](int count, double* values) {
      std::istringstream args(rest);
      std::string token;
      for (int k = 0; k < count; ++k) {
        if (!(args >> token) || !parse_number(token, values[k])) {
          if (k == 1 && count == 3) {  // "Kd 0.5" means grey
            values[1] = values[2] = values[0];
            return true;
          }
          warn("malformed '" + key + "' statement '" + rest + "' is ignored");
          return false;
        }
      }
      return true;
    };
    double v[3];
    if (key == "Kd" && numbers(3, v)) m.Kd = Eigen::Vector3d(v[0], v[1], v[2]);
    else if (key == "Ks" && numbers(3, v)) {
      m.Ks = Eigen::Vector3d(v[0], v[1], v[2]);
      m.has_Ks = true;
    } else if (key == "d" && numbers(1, v)) {
      m.d = v[0];
      have_d = true;
    } else if (key == "Tr" && numbers(1, v)) {
      if (!have_d) m.d = 1.0 - v[0];
    } else if (key == "Ns" && numbers(1, v)) m.Ns = std::max(v[0], 0.0);
    else if (key == "Pr" && numbers(1, v)) m.Pr = std::max(v[0], 0.0);
    else if (key == "Pm" && numbers(1, v)) m.Pm = std::max(v[0], 0.0);
    else if (key == "map_Kd") {
      const std::string file = texture_file(rest);
      if (file.empty()) warn("'map_Kd' names no file");
      else m.map_Kd = (folder / file).lexically_normal().string();
    }
  }
  return out;
}

std::vector<MtlMaterial> read_mtl(const std::string& path, std::vector<std::string>& warnings) {
  std::string text;
  try {
    text = read_file_bytes(path);
  } catch (const Error& e) {
    warnings.push_back(std::string(e.what()) + " (material library; exported with the default material)");
    return {};
  }
  std::vector<MtlMaterial> materials = parse_mtl(text, path, warnings);
  for (MtlMaterial& m : materials) {
    if (m.map_Kd.empty()) continue;
    try {
      const std::string bytes = read_file_bytes(m.map_Kd);
      m.texture.assign(bytes.begin(), bytes.end());
    } catch (const Error& e) {
      warnings.push_back(path + ": material '" + m.name + "': texture " + e.what() + "; exported untextured");
    }
  }
  return materials;
}

}  // namespace cw
