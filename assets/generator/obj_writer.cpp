#include "assets/generator/obj_writer.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/base/error.h"
#include "core/base/resources.h"

namespace cw::assets {

// printf %.Nf, but never "-0.000": tiny negatives are written as zero.
static void append_fixed(std::string& out, double x, int decimals) {
  const double unit = std::pow(10.0, -decimals);
  if (std::abs(x) < 0.5 * unit) x = 0.0;
  char buf[64];
  std::snprintf(buf, sizeof buf, " %.*f", decimals, x);
  out += buf;
}

std::string obj_text(const Mesh& mesh, int position_decimals, int normal_decimals, const std::string& header) {
  std::string out;
  out.reserve(size_t(mesh.V.rows()) * 64 + mesh.F.size() * 48);
  std::istringstream lines(header);
  for (std::string line; std::getline(lines, line);) out += "# " + line + "\n";
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
    out += "v";
    for (int c = 0; c < 3; ++c) append_fixed(out, mesh.V(v, c), position_decimals);
    out += "\n";
  }
  for (Eigen::Index n = 0; n < mesh.N.rows(); ++n) {
    out += "vn";
    for (int c = 0; c < 3; ++c) append_fixed(out, mesh.N(n, c), normal_decimals);
    out += "\n";
  }
  const bool normals = !mesh.FN.empty();
  if (normals && mesh.FN.size() != mesh.F.size()) throw Error("obj_text: FN must match F");
  for (size_t f = 0; f < mesh.F.size(); ++f) {
    out += "f";
    for (size_t k = 0; k < mesh.F[f].size(); ++k) {
      out += " " + std::to_string(mesh.F[f][k] + 1);
      if (normals) out += "//" + std::to_string(mesh.FN[f][k] + 1);
    }
    out += "\n";
  }
  return out;
}

void write_generated_obj(const std::string& path, const Mesh& mesh, int position_decimals, int normal_decimals,
                         const std::string& header) {
  write_file_atomic(path, obj_text(mesh, position_decimals, normal_decimals, header));
}

}  // namespace cw::assets
