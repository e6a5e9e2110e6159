#pragma once
// Golden-image comparison shared by the screenshot tests. The comparison tolerates llvmpipe/driver
// variations (a pixel differs only when a channel is off by more than kChannelThreshold; at most
// kMaxDifferingFraction of the pixels may differ and the mean absolute error must stay under
// kMaxMeanError) but fails when the mesh or cage is drawn in the wrong place, shape or shading.
//
// Regenerate goldens after an intended visual change: CAGEWARP_UPDATE_GOLDENS=1 ctest -R test_render
// On a mismatch the rendered image is written to <build>/golden_failures/ for inspection.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "render/image.h"

namespace cw_test {

constexpr int kChannelThreshold = 40;
constexpr double kMaxDifferingFraction = 0.02;
constexpr double kMaxMeanError = 3.0;

inline bool updating_goldens() {
  const char* env = std::getenv("CAGEWARP_UPDATE_GOLDENS");
  return env && std::string(env) == "1";
}

inline std::filesystem::path golden_path(const std::string& name) {
  return std::filesystem::path(CAGEWARP_SOURCE_DIR) / "tests" / "golden" / name;
}

// Compares `image` with tests/golden/<name> (or rewrites the golden when updating).
inline void expect_matches_golden(const cw::Image& image, const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path golden = golden_path(name);
  if (updating_goldens()) {
    fs::create_directories(golden.parent_path());
    cw::write_png(golden.string(), image);
    std::printf("updated golden %s\n", golden.c_str());
    return;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing; run with CAGEWARP_UPDATE_GOLDENS=1 to create it";
  const cw::Image expected = cw::read_png(golden.string());
  ASSERT_EQ(image.width, expected.width) << name;
  ASSERT_EQ(image.height, expected.height) << name;
  const cw::ImageDifference d = cw::compare_images(image, expected, kChannelThreshold);
  const bool ok = d.differing_fraction <= kMaxDifferingFraction && d.mean_abs_error <= kMaxMeanError;
  if (!ok) {
    const fs::path out = fs::path(CAGEWARP_BUILD_DIR) / "golden_failures" / name;
    fs::create_directories(out.parent_path());
    cw::write_png(out.string(), image);
    ADD_FAILURE() << name << ": " << 100.0 * d.differing_fraction << "% of pixels differ (limit "
                  << 100.0 * kMaxDifferingFraction << "%), mean abs error " << d.mean_abs_error << " (limit "
                  << kMaxMeanError << "); actual image written to " << out;
  }
}

}  // namespace cw_test
