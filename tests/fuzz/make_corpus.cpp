// Writes the glTF and GLB seeds of the fuzz corpus (tests/fuzz/corpus/{gltf,glb}) with the project's own
// writers and the tests' hand-built fixtures (tests/gltf_fixtures.h): a fresh model from an OBJ, a
// textured node hierarchy with an instanced mesh (and its round trip through write_gltf), a morph
// animation, a skinned animation. Run by hand after a format change: make_fuzz_corpus CORPUS_DIR.
#include <cstdio>
#include <string>
#include <vector>

#include "core/animation/gltf_animation_export.h"
#include "core/animation/linear_blend_skinning.h"
#include "core/base/resources.h"
#include "core/io/gltf_io.h"
#include "core/io/obj_io.h"
#include "tests/fuzz/fuzz_harness.h"
#include "tests/gltf_fixtures.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_corpus CORPUS_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const auto put = [&](const std::string& name, const std::string& bytes) {
    const bool binary = name.size() > 4 && name.compare(name.size() - 4, 4, ".glb") == 0;
    cw::write_file_atomic(dir + (binary ? "/glb/" : "/gltf/") + name, bytes);
  };
  const cw::Mesh box = cw::parse_obj(cw::fuzz::kMeshObj, "mesh.obj");
  for (bool binary : {false, true}) {
    const std::string ext = binary ? ".glb" : ".gltf";
    put("obj_export" + ext, cw::format_gltf(box, binary));
    cw_test::TexturedScene scene;
    const std::string textured = binary ? scene.b.glb_bytes() : scene.b.gltf_text();
    put("textured_hierarchy" + ext, textured);
    put("textured_roundtrip" + ext, cw::format_gltf(cw::parse_gltf(textured, "t" + ext, ""), binary));
    Eigen::MatrixXd moved = box.V;
    moved.col(0) *= 1.5;
    put("morph_animation" + ext, cw::format_morph_animation(box, {0.0, 1.0}, {box.V, moved}, binary));
    cw::SkinnedAnimation skinned;
    skinned.skeleton = cw::make_bone_chain(Eigen::Vector3d(0, 0, -0.5), Eigen::Vector3d(0, 0, 0.5), 2);
    skinned.weights = cw::bone_weights(box.V, box.F, skinned.skeleton);
    skinned.times = {0.0, 1.0};
    std::vector<Eigen::Quaterniond> bent = cw::rest_pose(skinned.skeleton);
    bent[1] = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()));
    skinned.poses = {cw::rest_pose(skinned.skeleton), bent};
    put("skinned_animation" + ext, cw::format_skinned_animation(box, skinned, binary));
  }
  return 0;
}
