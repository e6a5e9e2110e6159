#pragma once
// Checking written glTF files: the Khronos glTF validator (tests/validate_gltf.js over build/node,
// installed by .ci/install-deps.sh) as one call giving a file's errors and warnings (a missing node or
// validator gives -1 and says how to install it, so a test asserting 0 errors fails instead of
// skipping), and reading files back with tinygltf (images kept encoded) and their accessors.
#include <tiny_gltf.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace cw_test {

struct ValidatorReport {
  int errors = -1, warnings = -1;  // -1: the validator did not run
  std::string output;
};

inline ValidatorReport validate_gltf(const std::string& file) {
  const std::filesystem::path source = CAGEWARP_SOURCE_DIR;
  ValidatorReport report;
  if (!std::filesystem::exists(source / "build" / "node" / "node_modules" / "gltf-validator" / "package.json")) {
    report.output = "the Khronos glTF validator is missing in build/node (run .ci/install-deps.sh)";
    return report;
  }
  const CommandResult r = run_command("CAGEWARP_NODE_DIR='" + (source / "build" / "node").string() + "' node '" +
                                      (source / "tests" / "validate_gltf.js").string() + "' '" + file + "'");
  report.output = r.output;
  if (std::sscanf(r.output.c_str(), "errors: %d warnings: %d", &report.errors, &report.warnings) != 2)
    report.errors = report.warnings = -1;
  return report;
}

// Encoded images stay bytes (no decoding needed here).
inline bool raw_image(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void*) {
  image->image.assign(bytes, bytes + size);
  return true;
}

inline tinygltf::Model load_model(const std::string& path) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(raw_image, nullptr);
  std::string err, warn;
  const bool ok = path.size() > 4 && path.substr(path.size() - 4) == ".glb"
                      ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                      : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  EXPECT_TRUE(ok) << path << ": " << err;
  return model;
}

// Elements of a (non-sparse) float / uint8 / uint16 / uint32 accessor as doubles, row-major.
inline std::vector<double> accessor_values(const tinygltf::Model& m, int index) {
  const tinygltf::Accessor& a = m.accessors.at(static_cast<size_t>(index));
  const tinygltf::BufferView& v = m.bufferViews.at(static_cast<size_t>(a.bufferView));
  const int n = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  const int size = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  const size_t stride = v.byteStride ? v.byteStride : static_cast<size_t>(n * size);
  const unsigned char* base = m.buffers.at(static_cast<size_t>(v.buffer)).data.data() + v.byteOffset + a.byteOffset;
  std::vector<double> out;
  for (size_t i = 0; i < a.count; ++i)
    for (int c = 0; c < n; ++c) {
      const unsigned char* p = base + i * stride + static_cast<size_t>(c * size);
      if (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
        float f;
        std::memcpy(&f, p, 4);
        out.push_back(f);
      } else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
        uint32_t u;
        std::memcpy(&u, p, 4);
        out.push_back(u);
      } else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
        uint16_t u;
        std::memcpy(&u, p, 2);
        out.push_back(u);
      } else {
        out.push_back(*p);
      }
    }
  return out;
}

}  // namespace cw_test
