// The include rules of docs/architecture.md ("Folders"):
// - core/, worlds/, estimators/ and planners/ include none of each other's
//   headers (core/ excepted); only experiments/ sees them all;
// - inside experiments/, the folders are the pipeline and include one way
//   only, each the folders before it (and itself):
//     rows (experiments/*.hpp) <- spec <- episode <- results <- run
//       <- analysis <- report, studies <- cli
//   report/ and studies/ stand side by side and include neither the other.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>

#include "cli.hpp"

namespace fs = std::filesystem;

namespace {

struct Include {
  fs::path file;  // the including file
  int line = 0;
  std::string target;  // the included path, e.g. "experiments/spec/spec.hpp"
};

bool source_file(const fs::path& p) {
  const auto ext = p.extension();
  return ext == ".hpp" || ext == ".cpp" || ext == ".in";
}

/// Every `#include "..."`/`<...>` of our folders in the files under `dir`.
std::vector<Include> includes_under(const fs::path& dir, int* files) {
  static const std::regex include(R"(^\s*#\s*include\s*[<"]([^">]+)[">])");
  std::vector<Include> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || !source_file(e.path())) continue;
    ++*files;
    std::ifstream in(e.path());
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      std::smatch m;
      if (std::regex_search(line, m, include)) out.push_back({e.path(), n, m[1]});
    }
  }
  return out;
}

/// The pipeline rank of an experiments/ folder ("" is the root: rows.hpp, version.hpp).
const std::map<std::string, int>& ranks() {
  static const std::map<std::string, int> r = {
      {"", 0},         {"spec", 1},   {"episode", 2}, {"results", 3}, {"run", 4},
      {"analysis", 5}, {"report", 6}, {"studies", 6}, {"cli", 7}};
  return r;
}

/// The experiments/ folder of a path relative to the source root
/// ("experiments/spec/spec.hpp" -> "spec", "experiments/rows.hpp" -> "").
std::string folder_of(const std::string& rel) {
  const std::string rest = rel.substr(std::string("experiments/").size());
  const auto slash = rest.find('/');
  return slash == std::string::npos ? "" : rest.substr(0, slash);
}

}  // namespace

TEST(Layering, LibraryFoldersStayApart) {
  const std::vector<std::string> folders = {"core", "worlds", "estimators", "planners"};
  const std::set<std::string> ours = {"core", "worlds", "estimators", "planners", "experiments"};
  int files = 0;
  for (const auto& from : folders) {
    for (const auto& inc : includes_under(foresight::testing::source(from), &files)) {
      const auto slash = inc.target.find('/');
      if (slash == std::string::npos) continue;
      const std::string to = inc.target.substr(0, slash);
      if (!ours.count(to)) continue;  // Eigen/, boost/, nlohmann/ ...
      EXPECT_TRUE(to == from || to == "core") << inc.file << ":" << inc.line << " includes " << to << "/";
    }
  }
  EXPECT_GT(files, 10);
}

TEST(Layering, ExperimentFoldersIncludeOneWay) {
  const fs::path root = foresight::testing::source("experiments");
  int files = 0, checked = 0;
  for (const auto& inc : includes_under(root, &files)) {
    if (inc.target.rfind("experiments/", 0) != 0) continue;
    const std::string rel_from = "experiments/" + fs::relative(inc.file, root).generic_string();
    const std::string from = folder_of(rel_from), to = folder_of(inc.target);
    ASSERT_TRUE(ranks().count(from)) << inc.file << ": a folder the layering does not know: " << from;
    ASSERT_TRUE(ranks().count(to)) << inc.file << ":" << inc.line << " includes an unknown folder " << to;
    // (A header CMake generates from NAME.in lives in the build tree.)
    EXPECT_TRUE(fs::exists(foresight::testing::source(inc.target)) ||
                fs::exists(foresight::testing::source(inc.target + ".in")))
        << inc.file << ":" << inc.line << " includes a missing " << inc.target;
    const int a = ranks().at(from), b = ranks().at(to);
    EXPECT_TRUE(from == to || b < a)
        << inc.file << ":" << inc.line << " includes " << inc.target << ": experiments/" << from
        << "/ may include only the folders before it (docs/architecture.md)";
    ++checked;
  }
  EXPECT_GT(files, 30);
  EXPECT_GT(checked, 50);
}

// The backward includes of issue 13, each named: they must not come back,
// even inside one folder.
TEST(Layering, NoBackwardIncludes) {
  const std::vector<std::pair<std::string, std::string>> forbidden = {
      {"experiments/episode/trial.cpp", "experiments/analysis/summary.hpp"},   // was for median()
      {"experiments/episode/episode.cpp", "experiments/episode/trial.hpp"},   // was for TrialResult
      {"experiments/episode/episode.hpp", "experiments/episode/trial.hpp"},
      {"experiments/analysis/summary.cpp", "experiments/results/recorder.hpp"},  // was for version_string()
      {"experiments/analysis/summary.hpp", "experiments/results/recorder.hpp"},
  };
  for (const auto& [file, target] : forbidden) {
    const fs::path p = foresight::testing::source(file);
    ASSERT_TRUE(fs::exists(p)) << p;
    std::ifstream in(p);
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      EXPECT_EQ(line.find("#include \"" + target + "\""), std::string::npos)
          << file << ":" << n << " includes " << target;
    }
  }
}
