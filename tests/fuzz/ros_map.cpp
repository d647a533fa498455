// Fuzz target: a ROS map_server YAML and its image. The input is the YAML,
// a NUL byte, then the image (written as map.pgm and map.png in the scratch
// directory, so `image: map.pgm` or `image: map.png` finds it); the image is
// also read on its own.
#include <algorithm>

#include "fuzz.hpp"
#include "worlds/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const char* p = reinterpret_cast<const char*>(data);
  const char* nul = std::find(p, p + size, '\0');
  const size_t yaml_size = static_cast<size_t>(nul - p);
  const size_t image_at = std::min(size, yaml_size + 1);
  using namespace foresight;
  const std::string yaml = fuzz::write_file("map.yaml", p, yaml_size);
  const std::string pgm = fuzz::write_file("map.pgm", p + image_at, size - image_at);
  fuzz::write_file("map.png", p + image_at, size - image_at);
  fuzz::expect_input_error_or_success([&] {
    const auto img = worlds::read_image(pgm);
    if (img.value.size() != static_cast<size_t>(img.width) * static_cast<size_t>(img.height)) std::abort();
  });
  fuzz::expect_input_error_or_success([&] {
    const auto m = worlds::read_ros_map(yaml);
    if (m.grid.width() < 1 || m.grid.height() < 1 || !(m.resolution > 0)) std::abort();
  });
  return 0;
}
