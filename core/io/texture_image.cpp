#include "core/io/texture_image.h"

#include "core/base/error.h"

// The project's stb_image implementation (render/image.cpp reads PNGs through it too).
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_ONLY_JPEG
#include <stb/stb_image.h>

namespace cw {

TextureImage decode_texture_image(const std::vector<unsigned char>& bytes, const std::string& name) {
  constexpr int kMaxSide = 16384;  // the least GL_MAX_TEXTURE_SIZE OpenGL 4.1 allows: every image fits the renderer
  if (bytes.empty()) throw Error(name, "cannot decode image: no image data");
  if (bytes.size() > 0x7FFFFFFFu) throw Error(name, "cannot decode image: over 2 GiB");
  int w = 0, h = 0, channels = 0;
  const int size = static_cast<int>(bytes.size());
  if (!stbi_info_from_memory(bytes.data(), size, &w, &h, &channels))
    throw Error(name, std::string("cannot decode image: ") +
                          (stbi_failure_reason() ? stbi_failure_reason() : "not a PNG or JPEG"));
  if (w <= 0 || h <= 0 || w > kMaxSide || h > kMaxSide)
    throw Error(name, "cannot decode image: " + std::to_string(w) + "x" + std::to_string(h) +
                          " pixels is outside 1.." + std::to_string(kMaxSide) + " per side");
  unsigned char* data = stbi_load_from_memory(bytes.data(), size, &w, &h, &channels, 4);
  if (!data)
    throw Error(name, std::string("cannot decode image: ") +
                          (stbi_failure_reason() ? stbi_failure_reason() : "unknown error"));
  TextureImage image;
  image.width = w;
  image.height = h;
  image.rgba.assign(data, data + static_cast<size_t>(w) * h * 4);
  stbi_image_free(data);
  return image;
}

}  // namespace cw
