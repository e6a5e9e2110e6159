#pragma once
// Perceptual colormaps for weight heatmaps (and the editor's legend). Inputs t in [0,1] (clamped),
// output linear-ish display RGB in [0,1]. Viridis: van der Walt & Smith (matplotlib, 2015), sampled
// as a 9-stop table and interpolated; Turbo: Mikhailov (Google AI blog, 2019), polynomial fit.
// The renderer uploads these as a 256-entry lookup texture, so the GPU heatmap and the editor's
// legend use the same colours.
#include <glm/glm.hpp>
#include <string>

namespace cw {

enum class Colormap { Viridis, Turbo };

glm::vec3 colormap(Colormap map, float t);
// "viridis", "turbo"; throws cw::Error on an unknown name.
Colormap parse_colormap(const std::string& name);

}  // namespace cw
