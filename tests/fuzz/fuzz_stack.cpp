// libFuzzer target: deformer stack files as `cagewarp deform MESH --stack STACK.json` reads them: load, then
// apply to a small mesh (the scratch folder's cage.obj / cage_posed.obj are there for "cage" entries).
#include "core/deformers/deformer_stack.h"
#include "core/io/mesh_io.h"
#include "tests/fuzz/fuzz_harness.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const cw::Mesh mesh = cw::load_mesh(cw::fuzz::scratch_dir() + "/mesh.obj");
  return cw::fuzz::expect_result_or_error([&] {
    const cw::DeformerStack stack = cw::DeformerStack::load(cw::fuzz::write_input("stack.json", data, size));
    stack.apply(mesh);
  });
}
