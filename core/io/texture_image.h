#pragma once
// Decoding of texture images (PNG, JPEG) held in memory, through stb_image (the one stb_image
// implementation of the project lives in texture_image.cpp).
// Input: the encoded bytes and a name for messages. Output: RGBA8 pixels, top row first, the colour
// values as stored (for a base colour texture: sRGB-encoded, glTF 2.0 section 3.9.2).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace cw {

struct TextureImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4 bytes, top row first
  std::uint8_t* pixel(int x, int y) { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
  const std::uint8_t* pixel(int x, int y) const { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
};

// Throws cw::Error("<name>: cannot decode image: <reason>") when the bytes are not a PNG or JPEG stb
// can read, or when the image is larger than 16384 pixels on a side.
TextureImage decode_texture_image(const std::vector<unsigned char>& bytes, const std::string& name);

}  // namespace cw
