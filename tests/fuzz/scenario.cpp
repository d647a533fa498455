// Fuzz target: a MovingAI .scen file.
#include "fuzz.hpp"
#include "worlds/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  foresight::fuzz::expect_input_error_or_success([&] {
    const auto s = foresight::worlds::parse_scenario(text, "fuzz.scen");
    for (const auto& q : s.queries)
      if (q.width < 1 || q.height < 1 || q.start.x < 0 || q.start.y < 0 || q.start.x >= q.width ||
          q.start.y >= q.height || q.goal.x < 0 || q.goal.y < 0 || q.goal.x >= q.width ||
          q.goal.y >= q.height || !(q.tolerance >= 0))
        std::abort();
  });
  return 0;
}
