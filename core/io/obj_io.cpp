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
#include <string_view>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/base/error.h"
#include "core/base/resources.h"
#include "core/base/thread_count.h"
#include "core/io/gltf_io.h"
#include "core/io/mtl_io.h"

namespace cw {

namespace {

// A name with a NUL byte would open a shorter path; a folder opens, but seeking to its end gives a
// size in the exabytes (found by fuzz_obj: `mtllib` followed by NUL bytes named the OBJ's folder).
void check_readable_path(const std::string& path) {
  if (path.find('\0') != std::string::npos) {
    std::string shown;
    for (char c : path) shown += c == '\0' ? std::string("\\0") : std::string(1, c);
    throw Error(shown, "file name contains a NUL byte");
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(path, "cannot read file: it is a folder");
}

// A regular file's bytes mapped read-only and populated in one call (no copy, no zeroed buffer, no
// page fault per 4 KiB as a read() buffer would take); other files (pipes) are read into `copy`.
class FileText {
 public:
  explicit FileText(const std::string& path) {
    check_readable_path(path);
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    struct stat st {};
    if (fd >= 0 && ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* p = ::mmap(nullptr, static_cast<size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p != MAP_FAILED) {
        map_ = p;
        text_ = std::string_view(static_cast<const char*>(p), static_cast<size_t>(st.st_size));
      }
    }
    if (fd >= 0) ::close(fd);
    if (!map_) {
      copy_ = read_file_bytes(path);
      text_ = copy_;
    }
  }
  ~FileText() {
    if (map_) ::munmap(map_, text_.size());
  }
  FileText(const FileText&) = delete;
  FileText& operator=(const FileText&) = delete;
  std::string_view text() const { return text_; }

 private:
  void* map_ = nullptr;
  std::string copy_;
  std::string_view text_;
};

}  // namespace

std::string read_file_bytes(const std::string& path) {
  check_readable_path(path);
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
  ObjParser(std::string_view text, const std::string& path) : text_(text), path_(path) {}

  // After parse(): the `mtllib` statements (each the rest of its line) and the `usemtl` runs: from
  // face `first_face` on, the material `name` (faces before the first run have none). Runs, not a
  // name per face: a string per face was 1.5 MB of page faults for a 46k-face mesh.
  struct MaterialRun {
    size_t first_face;
    std::string name;
  };
  std::vector<std::string> libraries_;
  std::vector<MaterialRun> material_runs_;
  size_t face_count() const { return face_lines_.size(); }  // F_ itself is moved into the mesh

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
    F_.reserve(f);
    face_lines_.reserve(f);
    faces_expected_ = f;  // FUV_ / FN_ take it when their first face comes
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
      material_runs_.push_back({F_.size(), rest_of_line(c)});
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
    if (all_uv) push_corners(FUV_, fuv);
    if (all_n) push_corners(FN_, fn);
    F_.emplace_back(fv.begin(), fv.end());
    face_lines_.push_back(line_);
  }

  // The UV or normal corners of face F_.size(); the faces before it without any stay empty, and a
  // channel no face uses is never filled (one empty vector per face was 1 MB of page faults).
  void push_corners(Polygons& channel, const std::vector<int>& corners) {
    if (channel.empty()) channel.reserve(faces_expected_);
    channel.resize(F_.size());
    channel.emplace_back(corners.begin(), corners.end());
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
    for (Polygons* channel : {&FUV_, &FN_})
      if (!channel->empty()) channel->resize(mesh.F.size());

    auto every_face = [](const Polygons& channel) {
      return std::none_of(channel.begin(), channel.end(), [](const std::vector<int>& f) { return f.empty(); });
    };
    const bool any_uv = !FUV_.empty(), every_uv = every_face(FUV_);
    const bool any_n = !FN_.empty(), every_n = every_face(FN_);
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

  std::string_view text_;
  const std::string& path_;
  int line_ = 0;
  size_t faces_expected_ = 0;
  std::vector<double> positions_, uvs_, normals_;
  Polygons F_, FUV_, FN_;
  std::vector<int> face_lines_;
  std::vector<int> corner_v_, corner_vt_, corner_vn_;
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
  const auto& runs = parser.material_runs_;
  auto run_end = [&](size_t r) { return r + 1 < runs.size() ? runs[r + 1].first_face : parser.face_count(); };
  bool named_faces = false;  // some face follows a non-empty usemtl
  for (size_t r = 0; r < runs.size(); ++r) named_faces = named_faces || (!runs[r].name.empty() && runs[r].first_face < run_end(r));
  if (parser.libraries_.empty() && !named_faces) return;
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
  std::vector<int> face_material(parser.face_count(), -1);
  std::set<std::string> unknown;
  for (size_t r = 0; r < runs.size(); ++r) {
    const size_t end = run_end(r);
    if (runs[r].first_face == end) continue;  // a usemtl without faces
    const std::string& name = runs[r].name;
    auto it = index_of.find(name);
    std::fill(face_material.begin() + static_cast<std::ptrdiff_t>(runs[r].first_face),
              face_material.begin() + static_cast<std::ptrdiff_t>(end), it == index_of.end() ? -1 : it->second);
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

void append_rows(std::string& out, const char* key, const Eigen::MatrixXd& M, Eigen::Index begin, Eigen::Index end) {
  for (Eigen::Index i = begin; i < end; ++i) {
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
  const FileText file(path);
  ObjParser parser(file.text(), path);
  Mesh mesh = parser.parse();
  attach_materials(mesh, parser);
  return mesh;
}

namespace {

// The OBJ text as pieces in file order, each formatted by one task (up to kRowsPerPiece lines), the
// tasks spread over the hardware threads: formatting (shortest round-trip doubles, 137k of them for
// the 23k-vertex creature with normals) was a tenth of a one-shot `deform`, all on one core.
std::vector<std::string> format_obj_pieces(const Mesh& mesh, const ObjWriteOptions& options) {
  Eigen::MatrixXd recomputed;
  const Eigen::MatrixXd* N = &mesh.N;
  const Polygons* FN = &mesh.FN;
  if (options.recompute_normals) {
    recomputed = vertex_normals(mesh.V, triangulate(mesh.F));
    N = &recomputed;
    FN = &mesh.F;
  }
  const bool has_uv = mesh.UV.rows() > 0 && mesh.FUV.size() == mesh.F.size();
  const bool has_n = N->rows() > 0 && FN->size() == mesh.F.size();

  struct Piece {
    const char* key;             // "v", "vt", "vn", or nullptr for faces
    const Eigen::MatrixXd* rows;  // the matrix of a key
    Eigen::Index begin, end;
  };
  constexpr Eigen::Index kRowsPerPiece = 8192;
  std::vector<Piece> pieces;
  auto split = [&](const char* key, const Eigen::MatrixXd* M, Eigen::Index count) {
    for (Eigen::Index b = 0; b < count; b += kRowsPerPiece) pieces.push_back({key, M, b, std::min(count, b + kRowsPerPiece)});
  };
  split("v", &mesh.V, mesh.V.rows());
  if (has_uv) split("vt", &mesh.UV, mesh.UV.rows());
  if (has_n) split("vn", N, N->rows());
  split(nullptr, nullptr, static_cast<Eigen::Index>(mesh.F.size()));

  std::vector<std::string> text(pieces.size() + 1);
  text[0] = "# written by cagewarp\n";
  parallel_chunks(static_cast<long long>(pieces.size()), 0, 1, {}, [&](long long p, long long, int) {
    const Piece& piece = pieces[static_cast<size_t>(p)];
    std::string& out = text[static_cast<size_t>(p) + 1];
    if (piece.key) {
      out.reserve(static_cast<size_t>(piece.end - piece.begin) * (3 + 25 * static_cast<size_t>(piece.rows->cols())));
      append_rows(out, piece.key, *piece.rows, piece.begin, piece.end);
      return;
    }
    out.reserve(static_cast<size_t>(piece.end - piece.begin) * 40);
    for (size_t f = static_cast<size_t>(piece.begin); f < static_cast<size_t>(piece.end); ++f) {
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
  });
  return text;
}

}  // namespace

std::string format_obj(const Mesh& mesh, const ObjWriteOptions& options) {
  const std::vector<std::string> pieces = format_obj_pieces(mesh, options);
  size_t size = 0;
  for (const std::string& p : pieces) size += p.size();
  std::string out;
  out.reserve(size);
  for (const std::string& p : pieces) out += p;
  return out;
}

void write_obj(const std::string& path, const Mesh& mesh, const ObjWriteOptions& options) {
  const std::vector<std::string> pieces = format_obj_pieces(mesh, options);
  write_file_atomic(path, std::vector<std::string_view>(pieces.begin(), pieces.end()));
}

}  // namespace cw
