#pragma once
// Compact OBJ text for generated assets: fixed decimals (small, deterministic files), `v`, optional
// `vn` (per-corner indices FN), polygon faces. Written with cw::write_file_atomic.
#include <string>

#include "core/geometry/mesh.h"

namespace cw::assets {

std::string obj_text(const Mesh& mesh, int position_decimals, int normal_decimals, const std::string& header);
void write_generated_obj(const std::string& path, const Mesh& mesh, int position_decimals, int normal_decimals,
                         const std::string& header);

}  // namespace cw::assets
