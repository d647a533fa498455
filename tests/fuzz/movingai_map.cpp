// Fuzz target: a MovingAI .map file.
#include "fuzz.hpp"
#include "worlds/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  foresight::fuzz::expect_input_error_or_success([&] {
    const auto g = foresight::worlds::parse_movingai_map(text, "fuzz.map");
    if (g.width() < 1 || g.height() < 1) std::abort();
  });
  return 0;
}
