#include "render/colormap.h"

#include <algorithm>

#include "core/base/error.h"

namespace cw {

namespace {
// Viridis at t = 0, 1/8, ..., 1 (matplotlib's table, rounded to 3 decimals).
const glm::vec3 kViridis[9] = {{0.267f, 0.005f, 0.329f}, {0.279f, 0.175f, 0.483f}, {0.230f, 0.322f, 0.546f},
                               {0.173f, 0.449f, 0.558f}, {0.128f, 0.567f, 0.551f}, {0.153f, 0.683f, 0.503f},
                               {0.369f, 0.789f, 0.383f}, {0.678f, 0.864f, 0.190f}, {0.993f, 0.906f, 0.144f}};
}  // namespace

glm::vec3 colormap(Colormap map, float t) {
  t = std::clamp(t, 0.0f, 1.0f);
  if (map == Colormap::Viridis) {
    const float s = t * 8.0f;
    const int i = std::min(static_cast<int>(s), 7);
    return glm::mix(kViridis[i], kViridis[i + 1], s - static_cast<float>(i));
  }
  // Turbo: Mikhailov's polynomial approximation.
  const glm::vec4 kRed(0.13572138f, 4.61539260f, -42.66032258f, 132.13108234f);
  const glm::vec4 kGreen(0.09140261f, 2.19418839f, 4.84296658f, -14.18503333f);
  const glm::vec4 kBlue(0.10667330f, 12.64194608f, -60.58204836f, 110.36276771f);
  const glm::vec2 kRed2(-152.94239396f, 59.28637943f);
  const glm::vec2 kGreen2(4.27729857f, 2.82956604f);
  const glm::vec2 kBlue2(-89.90310912f, 27.34824973f);
  const glm::vec4 v4(1.0f, t, t * t, t * t * t);
  const glm::vec2 v2 = glm::vec2(v4.z, v4.w) * v4.z;
  return glm::clamp(glm::vec3(glm::dot(v4, kRed) + glm::dot(v2, kRed2), glm::dot(v4, kGreen) + glm::dot(v2, kGreen2),
                              glm::dot(v4, kBlue) + glm::dot(v2, kBlue2)),
                    0.0f, 1.0f);
}

Colormap parse_colormap(const std::string& name) {
  if (name == "viridis") return Colormap::Viridis;
  if (name == "turbo") return Colormap::Turbo;
  throw Error("colormap", "unknown colormap '" + name + "' (use viridis or turbo)");
}

}  // namespace cw
