#include "render/image.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <vector>

#include "core/base/error.h"
#include "core/base/resources.h"

// stb_image_write's implementation lives here; reading goes through core/io/texture_image.
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

namespace cw {

static void append_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::string*>(context);
  out->append(static_cast<const char*>(data), static_cast<size_t>(size));
}

void write_png(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<size_t>(image.width) * image.height * 4)
    throw Error(path, "cannot write an empty or malformed image");
  std::string bytes;
  if (!stbi_write_png_to_func(append_bytes, &bytes, image.width, image.height, 4, image.rgba.data(),
                              image.width * 4))
    throw Error(path, "PNG encoding failed");
  write_file_atomic(path, bytes);
}

Image read_png(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open file");
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return decode_texture_image(bytes, path);
}

ImageDifference compare_images(const Image& a, const Image& b, int channel_threshold) {
  if (a.width != b.width || a.height != b.height)
    throw Error("compare_images", "image sizes differ (" + std::to_string(a.width) + "x" + std::to_string(a.height) +
                                      " vs " + std::to_string(b.width) + "x" + std::to_string(b.height) + ")");
  ImageDifference d;
  const size_t n = static_cast<size_t>(a.width) * a.height;
  if (n == 0) return d;
  double sum = 0.0;
  size_t differing = 0;
  for (size_t i = 0; i < n; ++i) {
    int worst = 0;
    for (int c = 0; c < 3; ++c) {
      const int e = std::abs(int(a.rgba[i * 4 + c]) - int(b.rgba[i * 4 + c]));
      sum += e;
      worst = std::max(worst, e);
    }
    d.max_channel_error = std::max(d.max_channel_error, worst);
    if (worst > channel_threshold) ++differing;
  }
  d.mean_abs_error = sum / (3.0 * static_cast<double>(n));
  d.differing_fraction = static_cast<double>(differing) / static_cast<double>(n);
  return d;
}

}  // namespace cw
