#pragma once
// RGBA8 images as read back from the GPU, and PNG input/output (stb_image / stb_image_write).
#include <string>

#include "core/io/texture_image.h"

namespace cw {

// RGBA8, top row first: the same pixels core decodes textures into.
using Image = TextureImage;

// Encodes to PNG in memory and writes it with write_file_atomic. Throws cw::Error naming the path.
void write_png(const std::string& path, const Image& image);
// Reads a PNG (or JPEG) as RGBA8. Throws cw::Error("<path>: ...") when missing or not an image.
Image read_png(const std::string& path);

// Per-pixel comparison of two same-sized images: a pixel differs when any channel differs by more
// than `channel_threshold` (0..255). Throws cw::Error when the sizes differ.
struct ImageDifference {
  double mean_abs_error = 0.0;     // mean |a-b| over all RGB channels, 0..255
  double differing_fraction = 0.0; // fraction of pixels that differ
  int max_channel_error = 0;
};
ImageDifference compare_images(const Image& a, const Image& b, int channel_threshold = 24);

}  // namespace cw
