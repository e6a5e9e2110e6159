#pragma once
// Wavefront OBJ reading and writing.
// read_obj: `v`, `vt`, `vn` and `f` lines with every index form (`1`, `1/2`, `1//3`, `1/2/3`),
// negative (relative) indices and polygons; comments, `o`, `g`, `s`, `l`, `p` and other statements are
// tolerated; CRLF and trailing whitespace are fine.
// Materials (read_obj): `mtllib` files (relative to the OBJ's folder; several per statement, or one
// name with spaces) are read with mtl_io.h and each face gets the material of the `usemtl` before it.
// They travel as a material-only GltfSource (Mesh::gltf, gltf_io.h material_source: no blocks,
// face_material per face) so every glTF writer exports them. Problems are warnings in
// Mesh::gltf->warnings, never errors: a missing MTL file or texture, an unknown material name (its
// faces, and faces before any usemtl, get the default material). Output: Mesh with V in file
// order, F (polygons), and UV/FUV, N/FN when the file has them. UVs are kept in OBJ convention
// (origin bottom-left). If only some faces carry `vt`, the others point at one extra (0,0) UV; if only
// some carry `vn`, normals are dropped (they can be recomputed).
// Errors: cw::Error("mesh.obj:12", "malformed face index 'x'"), index out of range, NaN/Inf
// coordinates, empty mesh, unreadable file.
// write_obj: keeps vertex count and order, faces, UVs and normals (or recomputed normals).
#include <string>

#include "core/geometry/mesh.h"

namespace cw {

Mesh read_obj(const std::string& path);
// Parses OBJ text; `path` is only used in messages. Geometry only: `mtllib`/`usemtl` are ignored here
// (read_obj reads the materials, relative to the OBJ file).
Mesh parse_obj(const std::string& text, const std::string& path);

struct ObjWriteOptions {
  bool recompute_normals = false;  // write area-weighted vertex normals of V instead of mesh.N/FN
};

// Serialises to OBJ text (exact round trip of doubles).
std::string format_obj(const Mesh& mesh, const ObjWriteOptions& options = {});
// Writes atomically (write_file_atomic).
void write_obj(const std::string& path, const Mesh& mesh, const ObjWriteOptions& options = {});

// Reads a whole file into memory; cw::Error(path, "cannot open file: <reason>") on failure.
std::string read_file_bytes(const std::string& path);

}  // namespace cw
