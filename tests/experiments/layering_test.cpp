// DESIGN.md §2: core/, worlds/, estimators/ and planners/ include none of
// each other's headers (core/ excepted); only experiments/ sees them all.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "cli.hpp"

namespace fs = std::filesystem;

TEST(Layering, LibraryFoldersStayApart) {
  const std::vector<std::string> folders = {"core", "worlds", "estimators", "planners"};
  const std::regex include(R"(^\s*#\s*include\s*[<"]([a-z_]+)/)");
  int files = 0;
  for (const auto& from : folders) {
    for (const auto& e : fs::recursive_directory_iterator(foresight::testing::source(from))) {
      if (!e.is_regular_file()) continue;
      const auto ext = e.path().extension();
      if (ext != ".hpp" && ext != ".cpp" && ext != ".in") continue;
      ++files;
      std::ifstream in(e.path());
      std::string line;
      int n = 0;
      while (std::getline(in, line)) {
        ++n;
        std::smatch m;
        if (!std::regex_search(line, m, include)) continue;
        const std::string to = m[1];
        const bool ours = to == "core" || to == "worlds" || to == "estimators" || to == "planners" ||
                          to == "experiments";
        if (!ours) continue;  // Eigen/, boost/, nlohmann/ ...
        EXPECT_TRUE(to == from || to == "core")
            << e.path() << ":" << n << " includes " << to << "/";
      }
    }
  }
  EXPECT_GT(files, 10);
}
