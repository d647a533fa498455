// Counts the distinct colours of a PNG file (libpng), for tests of pictures.
#pragma once

#include <png.h>

#include <cstdio>
#include <set>
#include <string>
#include <vector>

namespace foresight::testing {

/// Distinct RGBA colours of the PNG at `path`; -1 when it cannot be read.
inline int distinct_png_colours(const std::string& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) return -1;
  image.format = PNG_FORMAT_RGBA;
  std::vector<png_byte> pixels(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr)) return -1;
  std::set<unsigned> colours;
  for (size_t i = 0; i + 3 < pixels.size(); i += 4)
    colours.insert(unsigned(pixels[i]) << 24 | unsigned(pixels[i + 1]) << 16 | unsigned(pixels[i + 2]) << 8 |
                   pixels[i + 3]);
  return static_cast<int>(colours.size());
}

}  // namespace foresight::testing
