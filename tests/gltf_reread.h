#pragma once
// Reading back what cagewarp wrote: a glTF/GLB file through tinygltf (images decoded, or kept as their
// encoded bytes), an accessor's elements as doubles, and the Khronos validator's report (tests/
// validate_gltf.js over build/node, installed by .ci/install-deps.sh), for the tests that check
// exported files.
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace cw_test {

// The Khronos validator (tests/validate_gltf.js) on `files`: one "errors: N warnings: M FILE" line per
// file, then its errors; status 0 when no file has errors.
inline CommandResult validate_gltf(const std::vector<std::string>& files) {
  std::string cmd = "node '" + std::string(CAGEWARP_SOURCE_DIR) + "/tests/validate_gltf.js'";
  for (const auto& f : files) cmd += " '" + f + "'";
  return run_command(cmd);
}

struct ValidatorReport {
  int errors = -1, warnings = -1;  // -1: the validator did not run
  std::string output;
};

// One file's errors and warnings; a missing node or validator gives -1 and says how to install it,
// so a test asserting 0 errors fails instead of skipping.
inline ValidatorReport validator_report(const std::string& file) {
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

// Image loader that keeps the encoded bytes (to compare embedded files byte for byte).
inline bool keep_encoded_image(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                               const unsigned char* bytes, int size, void*) {
  image->image.assign(bytes, bytes + size);
  return true;
}

inline tinygltf::Model load_gltf(const std::string& path, bool encoded_images = false) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  if (encoded_images) loader.SetImageLoader(keep_encoded_image, nullptr);
  std::string err, warn;
  const bool ok = path.size() > 4 && path.substr(path.size() - 4) == ".glb"
                      ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                      : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  EXPECT_TRUE(ok) << path << ": " << err;
  return model;
}

// Accessor elements as doubles (float, unsigned byte/short/int), honouring byteStride.
inline std::vector<double> read_accessor(const tinygltf::Model& m, int index) {
  const tinygltf::Accessor& a = m.accessors.at(static_cast<size_t>(index));
  const tinygltf::BufferView& v = m.bufferViews.at(static_cast<size_t>(a.bufferView));
  const auto& data = m.buffers.at(static_cast<size_t>(v.buffer)).data;
  const int comps = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  const int size = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  const size_t stride = v.byteStride ? v.byteStride : static_cast<size_t>(comps * size);
  std::vector<double> out;
  for (size_t e = 0; e < a.count; ++e)
    for (int c = 0; c < comps; ++c) {
      const unsigned char* p = data.data() + v.byteOffset + a.byteOffset + e * stride + static_cast<size_t>(c * size);
      switch (a.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); out.push_back(f); break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out.push_back(*p); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t u; std::memcpy(&u, p, 2); out.push_back(u); break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t u; std::memcpy(&u, p, 4); out.push_back(u); break; }
        default: ADD_FAILURE() << "unexpected component type";
      }
    }
  return out;
}

}  // namespace cw_test
