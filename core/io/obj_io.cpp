#include "core/io/obj_io.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/base/error.h"
#include "core/base/resources.h"
#include "core/io/gltf_io.h"
#include "core/io/mtl_io.h"

namespace cw {

std::string read_file_bytes(const std::string& path) {
  // A name with a NUL byte would open a shorter path; a folder opens, but seeking to its end gives a
  // size in the exabytes (found by fuzz_obj: `mtllib` followed by NUL bytes named the OBJ's folder).
  if (path.find('\0') != std::string::npos) {
    std::string shown;
    for (char c : path) shown += c == '\0' ? std::string("\\0") : std::string(1, c);
    throw Error(shown, "file name contains a NUL byte");
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(path, "cannot read file: it is a folder");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, std::string("cannot open file: ") + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw Error(path, "cannot read file (is it a folder?)");
  std::string bytes(static_cast<size_t>(size), '\0');
  in.seekg(0, std::ios::beg);
  in.read(bytes.data(), size);
  if (!in) throw Error(path, "cannot read file (is it a folder?)");
  return bytes;
}

namespace {

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Cursor over one line; tokens are separated by blanks.
struct LineCursor {
  const char* p;
  const char* end;
  void skip_blanks() {
    while (p < end && is_space(*p)) ++p;
  }
  bool at_end() {
    skip_blanks();
    return p >= end;
  }
  std::string_view token() {
    skip_blanks();
    const char* start = p;
    while (p < end && !is_space(*p)) ++p;
    return std::string_view(start, static_cast<size_t>(p - start));
  }
};

struct Corner {
  int v = 0, vt = 0, vn = 0;  // 0 = absent, otherwise as written (1-based or negative)
};

class ObjParser {
 public:
  ObjParser(const std::string& text, const std::string& path) : text_(text), path_(path) {}

  // After parse(): the `mtllib` statements (each the rest of its line) and per face the name of the
  // material in use (`usemtl`, "" before any).
  std::vector<std::string> libraries_;
  std::vector<std::string> face_material_;

  Mesh parse() {
    const char* p = text_.data();
    const char* const end = p + text_.size();
    reserve_for_lines(p, end);
    while (p < end) {
      const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(end - p)));
      if (!eol) eol = end;
      ++line_;
      parse_line(LineCursor{p, eol});
      p = eol + 1;
    }
    return finish();
  }

 private:
  // Capacities from one cheap pass over the line starts (an estimate: statements indented or split
  // by a backslash are not counted), so that the vectors do not grow, copy and page-fault their way up.
  void reserve_for_lines(const char* p, const char* end) {
    size_t v = 0, vt = 0, vn = 0, f = 0;
    while (p < end) {
      const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(end - p)));
      if (!eol) eol = end;
      if (eol - p >= 2 && p[0] == 'v') {
        v += is_space(p[1]) ? 1 : 0;
        vt += p[1] == 't' ? 1 : 0;
        vn += p[1] == 'n' ? 1 : 0;
      } else if (eol - p >= 2 && p[0] == 'f' && is_space(p[1])) {
        ++f;
      }
      p = eol + 1;
    }
    positions_.reserve(3 * v);
    uvs_.reserve(2 * vt);
    normals_.reserve(3 * vn);
    for (Polygons* faces : {&F_, &FUV_, &FN_}) faces->reserve(f);
    face_material_.reserve(f);
    face_lines_.reserve(f);
  }

  [[noreturn]] void fail(const std::string& problem) const {
    throw Error(path_ + ":" + std::to_string(line_), problem);
  }

  double number(LineCursor& c, const char* what) {
    std::string_view tok = c.token();
    if (tok.empty()) fail(std::string("missing ") + what);
    const char* first = tok.data();
    const char* last = first + tok.size();
    if (*first == '+') ++first;  // from_chars rejects an explicit plus sign
    double value = 0;
    auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec == std::errc::result_out_of_range) fail("coordinate '" + std::string(tok) + "' is out of range");
    if (ec != std::errc() || ptr != last) fail("malformed number '" + std::string(tok) + "'");
    if (!std::isfinite(value)) fail(std::string(what) + " '" + std::string(tok) + "' is NaN or infinite");
    return value;
  }

  int index(std::string_view part, std::string_view corner) {
    int value = 0;
    const char* first = part.data();
    const char* last = first + part.size();
    auto [ptr, ec] = std::from_chars(first, last, value);
    if (part.empty() || ec != std::errc() || ptr != last)
      fail("malformed face index '" + std::string(corner) + "'");
    if (value == 0) fail("face index 0 in '" + std::string(corner) + "' (OBJ indices start at 1)");
    return value;
  }

  // Resolves a 1-based or negative (relative) index against the number of elements defined so far.
  int resolve(int written, size_t defined, const char* kind, std::string_view corner) {
    if (written < 0) {
      const long long i = static_cast<long long>(defined) + written;
      if (i < 0)
        fail(std::string(kind) + " index " + std::to_string(written) + " in '" + std::string(corner) +
             "' is out of range (only " + std::to_string(defined) + " defined so far)");
      return static_cast<int>(i);
    }
    return written - 1;  // checked against the final count in finish()
  }

  void parse_line(LineCursor c) {
    std::string_view key = c.token();
    if (key.empty() || key[0] == '#') return;
    if (key == "v") {
      for (int k = 0; k < 3; ++k) positions_.push_back(number(c, "vertex coordinate"));
    } else if (key == "vt") {
      const double u = number(c, "texture coordinate");
      const double v = c.at_end() ? 0.0 : number(c, "texture coordinate");
      uvs_.push_back(u);
      uvs_.push_back(v);
    } else if (key == "vn") {
      for (int k = 0; k < 3; ++k) normals_.push_back(number(c, "normal coordinate"));
    } else if (key == "f") {
      parse_face(c);
    } else if (key == "usemtl") {
      material_ = rest_of_line(c);
    } else if (key == "mtllib") {
      const std::string names = rest_of_line(c);
      if (!names.empty()) libraries_.push_back(names);
    }
    // o, g, s, l, p and anything else: tolerated, not needed for deformation.
  }

  static std::string rest_of_line(LineCursor& c) {
    c.skip_blanks();
    const char* last = c.end;
    while (last > c.p && is_space(last[-1])) --last;
    return std::string(c.p, static_cast<size_t>(last - c.p));
  }

  void parse_face(LineCursor& c) {
    // Corners gather in reused buffers; each face then takes one allocation of its exact size per
    // channel (growing three fresh vectors per face was a third of the parse time).
    std::vector<int>& fv = corner_v_;
    std::vector<int>& fuv = corner_vt_;
    std::vector<int>& fn = corner_vn_;
    fv.clear();
    fuv.clear();
    fn.clear();
    bool all_uv = true, all_n = true;
    while (!c.at_end()) {
      std::string_view corner = c.token();
      std::string_view parts[3];
      int count = 0;
      size_t start = 0;
      for (size_t i = 0; i <= corner.size(); ++i) {
        if (i == corner.size() || corner[i] == '/') {
          if (count == 3) fail("malformed face index '" + std::string(corner) + "'");
          parts[count++] = corner.substr(start, i - start);
          start = i + 1;
        }
      }
      fv.push_back(resolve(index(parts[0], corner), positions_.size() / 3, "vertex", corner));
      if (count >= 2 && !parts[1].empty())
        fuv.push_back(resolve(index(parts[1], corner), uvs_.size() / 2, "texture coordinate", corner));
      else
        all_uv = false;
      if (count == 3 && !parts[2].empty())
        fn.push_back(resolve(index(parts[2], corner), normals_.size() / 3, "normal", corner));
      else
        all_n = false;
    }
    if (fv.size() < 3) fail("face has " + std::to_string(fv.size()) + " vertices (at least 3 needed)");
    F_.emplace_back(fv.begin(), fv.end());
    face_material_.push_back(material_);
    FUV_.emplace_back(all_uv ? fuv.begin() : fuv.end(), fuv.end());
    FN_.emplace_back(all_n ? fn.begin() : fn.end(), fn.end());
    face_lines_.push_back(line_);
  }

  void check_range(const Polygons& faces, size_t count, const char* kind) {
    for (size_t f = 0; f < faces.size(); ++f)
      for (int i : faces[f])
        if (i < 0 || static_cast<size_t>(i) >= count)
          throw Error(path_ + ":" + std::to_string(face_lines_[f]),
                      std::string(kind) + " index " + std::to_string(i + 1) + " is out of range (the file has " +
                          std::to_string(count) + ")");
  }

  Mesh finish() {
    Mesh mesh;
    mesh.path = path_;
    const size_t nv = positions_.size() / 3;
    if (nv == 0) throw Error(path_, "mesh is empty: no vertices ('v' lines)");
    check_range(F_, nv, "vertex");
    check_range(FUV_, uvs_.size() / 2, "texture coordinate");
    check_range(FN_, normals_.size() / 3, "normal");

    mesh.V = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(positions_.data(),
                                                                                         static_cast<Eigen::Index>(nv), 3);
    mesh.F = std::move(F_);

    bool any_uv = false, every_uv = true, any_n = false, every_n = true;
    for (size_t f = 0; f < mesh.F.size(); ++f) {
      if (FUV_[f].empty()) every_uv = false; else any_uv = true;
      if (FN_[f].empty()) every_n = false; else any_n = true;
    }
    if (any_uv) {
      size_t nuv = uvs_.size() / 2;
      if (!every_uv) {  // faces without `vt` share one extra (0,0) coordinate
        uvs_.push_back(0.0);
        uvs_.push_back(0.0);
        for (size_t f = 0; f < mesh.F.size(); ++f)
          if (FUV_[f].empty()) FUV_[f].assign(mesh.F[f].size(), static_cast<int>(nuv));
        ++nuv;
      }
      mesh.UV = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>(
          uvs_.data(), static_cast<Eigen::Index>(nuv), 2);
      mesh.FUV = std::move(FUV_);
    }
    if (any_n && every_n) {
      mesh.N = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
          normals_.data(), static_cast<Eigen::Index>(normals_.size() / 3), 3);
      mesh.FN = std::move(FN_);
    }
    return mesh;
  }

  const std::string& text_;
  const std::string& path_;
  int line_ = 0;
  std::vector<double> positions_, uvs_, normals_;
  Polygons F_, FUV_, FN_;
  std::vector<int> face_lines_;
  std::vector<int> corner_v_, corner_vt_, corner_vn_;
  std::string material_;
};

// The files of one `mtllib` statement, relative to `folder`: the whole statement when it names an
// existing file (names with spaces), else its blank-separated names.
std::vector<std::string> library_files(std::string statement, const std::filesystem::path& folder) {
  std::replace(statement.begin(), statement.end(), '\\', '/');
  std::error_code ec;  // a name too long for the file system is just not a file here
  if (std::filesystem::is_regular_file(folder / statement, ec)) return {(folder / statement).lexically_normal().string()};
  std::vector<std::string> files;
  std::istringstream names(statement);
  for (std::string name; names >> name;) files.push_back((folder / name).lexically_normal().string());
  return files;
}

// The materials of `mtllib` libraries as a material-only glTF source, with per face the index of its
// `usemtl` material (-1 before any usemtl or for a name no library defines, both warned about).
void attach_materials(Mesh& mesh, const ObjParser& parser) {
  if (parser.libraries_.empty() &&
      std::all_of(parser.face_material_.begin(), parser.face_material_.end(), [](const std::string& n) { return n.empty(); }))
    return;
  const std::filesystem::path folder = std::filesystem::path(mesh.path).parent_path();
  std::vector<std::string> warnings;
  std::vector<MtlMaterial> materials;
  for (const std::string& statement : parser.libraries_)
    for (const std::string& file : library_files(statement, folder)) {
      std::vector<MtlMaterial> more = read_mtl(file, warnings);
      materials.insert(materials.end(), more.begin(), more.end());
    }
  std::map<std::string, int> index_of;
  for (size_t i = 0; i < materials.size(); ++i) index_of.emplace(materials[i].name, static_cast<int>(i));
  std::vector<int> face_material;
  std::set<std::string> unknown;
  for (const std::string& name : parser.face_material_) {
    auto it = index_of.find(name);
    face_material.push_back(it == index_of.end() ? -1 : it->second);
    if (it == index_of.end() && !name.empty() && unknown.insert(name).second)
      warnings.push_back(mesh.path + ": material '" + name + "' is not defined by any mtllib; its faces get the default material");
  }
  mesh.gltf = material_source(materials, std::move(face_material), std::move(warnings));
}

void append_double(std::string& out, double x) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, x);  // shortest text that reads back exactly
  out.append(buf, static_cast<size_t>(ptr - buf));
}

void append_int(std::string& out, int x) {
  char buf[16];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, static_cast<size_t>(ptr - buf));
}

void append_rows(std::string& out, const char* key, const Eigen::MatrixXd& M) {
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    out += key;
    for (Eigen::Index c = 0; c < M.cols(); ++c) {
      out += ' ';
      append_double(out, M(i, c));
    }
    out += '\n';
  }
}

}  // namespace

Mesh parse_obj(const std::string& text, const std::string& path) { return ObjParser(text, path).parse(); }

Mesh read_obj(const std::string& path) {
  const std::string text = read_file_bytes(path);
  ObjParser parser(text, path);
  Mesh mesh = parser.parse();
  attach_materials(mesh, parser);
  return mesh;
}

std::string format_obj(const Mesh& mesh, const ObjWriteOptions& options) {
  Eigen::MatrixXd N = mesh.N;
  const Polygons* FN = &mesh.FN;
  if (options.recompute_normals) {
    N = vertex_normals(mesh.V, triangulate(mesh.F));
    FN = &mesh.F;
  }
  const bool has_uv = mesh.UV.rows() > 0 && mesh.FUV.size() == mesh.F.size();
  const bool has_n = N.rows() > 0 && FN->size() == mesh.F.size();

  std::string out;
  out.reserve(static_cast<size_t>(mesh.V.rows()) * 60 + mesh.F.size() * 40);
  out += "# written by cagewarp\n";
  append_rows(out, "v", mesh.V);
  if (has_uv) append_rows(out, "vt", mesh.UV);
  if (has_n) append_rows(out, "vn", N);
  for (size_t f = 0; f < mesh.F.size(); ++f) {
    out += 'f';
    for (size_t k = 0; k < mesh.F[f].size(); ++k) {
      out += ' ';
      append_int(out, mesh.F[f][k] + 1);
      if (has_uv || has_n) {
        out += '/';
        if (has_uv) append_int(out, mesh.FUV[f][k] + 1);
        if (has_n) {
          out += '/';
          append_int(out, (*FN)[f][k] + 1);
        }
      }
    }
    out += '\n';
  }
  return out;
}

void write_obj(const std::string& path, const Mesh& mesh, const ObjWriteOptions& options) {
  write_file_atomic(path, format_obj(mesh, options));
}

}  // namespace cw
