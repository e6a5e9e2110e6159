// libFuzzer target: glTF (JSON) files through load_mesh, the loader every command and the editor use.
#include "core/io/mesh_io.h"
#include "tests/fuzz/fuzz_harness.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return cw::fuzz::expect_result_or_error([&] { cw::load_mesh(cw::fuzz::write_input("in.gltf", data, size)); });
}
