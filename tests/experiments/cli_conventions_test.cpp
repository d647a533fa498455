// The command line's conventions (issue: results where researchers work):
// suggestions for misspelt options, positional arguments in help, -q,
// shell completion generated from the option tables, validate refusing a
// filter that runs nowhere, and every report figure through `foresight plot`.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <png.h>

#include <regex>
#include <set>

#include "cli.hpp"

using namespace foresight::testing;
using ::testing::HasSubstr;
using ::testing::Not;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

const std::string kTiny = source("tests/experiments/data/tiny.json");

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

TEST(CliConventions, MisspeltOptionsAndCommandsNameTheNearest) {
  const auto dir = fresh_dir("conv-typo");
  auto r = run_cli("run " + q(kTiny) + " --out " + q(dir / "o") + " --trails 2", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("unrecognised option '--trails' (did you mean '--trials'?)"));
  EXPECT_FALSE(fs::exists(dir / "o"));
  r = run_cli("export " + q(dir) + " --cvs x.csv", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("did you mean '--csv'?"));
  r = run_cli("valdate " + q(kTiny), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("unknown command 'valdate' (did you mean 'validate'?)"));
}

TEST(CliConventions, VersionIsTheOneResultsRecord) {
  const auto dir = fresh_dir("conv-version");
  const auto r = run_cli("--version", dir);
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, testing::MatchesRegex("foresight [0-9]+\\.[0-9]+\\.[0-9]+ \\(.*\\)\n"));
  EXPECT_TRUE(r.err.empty());
}

TEST(CliConventions, HelpShowsPositionalArgumentsAsSuch) {
  const auto dir = fresh_dir("conv-help");
  for (const auto& [cmd, usage] : std::vector<std::pair<std::string, std::string>>{
           {"run", "usage: foresight run EXP.json [options]"},
           {"validate", "usage: foresight validate EXP.json [options]"},
           {"render", "usage: foresight render DIR [options]"},
           {"plot", "usage: foresight plot DIR [options]"},
           {"merge", "usage: foresight merge OUT.db IN.db... [options]"},
           {"baseline", "usage: foresight baseline check|update BASELINE.json DIR... [options]"},
           {"scen", "usage: foresight scen FILE.scen [options]"}}) {
    const auto r = run_cli(cmd + " --help", dir);
    EXPECT_EQ(r.status, 0) << cmd;
    EXPECT_THAT(r.out, HasSubstr(usage)) << cmd;
    EXPECT_THAT(r.out, Not(HasSubstr("--experiment"))) << cmd;
    EXPECT_THAT(r.out, Not(HasSubstr("--dir "))) << cmd;
  }
}

TEST(CliConventions, QuietPrintsNothingAndProgressNamesItsUnit) {
  const auto dir = fresh_dir("conv-quiet");
  auto r = run_cli("run " + q(kTiny) + " --out " + q(dir / "a") + " --trials 1 -q", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");
  r = run_cli("run " + q(kTiny) + " --out " + q(dir / "b") + " --trials 1", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("### count=2"));
  // 2 configurations x 3 methods x 1 trial = 6 runs, named as such; the last report says done.
  EXPECT_THAT(r.err, HasSubstr("progress: 6/6 runs"));
  EXPECT_THAT(r.err, HasSubstr("done"));
  EXPECT_THAT(r.err, Not(HasSubstr("trials")));
}

TEST(CliConventions, ValidateRefusesAFilterThatRunsOnNoScenario) {
  const auto dir = fresh_dir("conv-validate");
  std::ofstream(dir / "t.json") << R"({"kind": "tracking", "name": "t", "trials": 2, "steps": 30,
    "scenarios": [{"label": "bounce", "motion": "bounce", "width": 20, "height": 20, "filter": {"motion": "cv_bounce"}}],
    "filters": [{"label": "KF", "estimator": "kf"}, {"label": "UKF", "estimator": "ukf"}]})";
  auto r = run_cli("validate " + q(dir / "t.json"), dir);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_THAT(r.err, HasSubstr("t.json: /filters/0: filter 'KF' cannot run on any scenario"));
  // A filter that runs somewhere keeps the file valid; the pairs left out are listed.
  r = run_cli("validate " + q(source("tests/data/tracking_small.json")), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("not run: bounce x KF"));
}

// Runs the generated bash completion for the words given; returns COMPREPLY, one per line.
std::string bash_complete(const fs::path& script, const std::string& words, int cword, const fs::path& dir) {
  const fs::path sh = dir / "complete.sh";
  std::ofstream(sh) << "source '" << script.string() << "'\nCOMP_WORDS=(" << words << ")\nCOMP_CWORD=" << cword
                    << "\n_foresight\nprintf '%s\\n' \"${COMPREPLY[@]}\"\n";
  const std::string cmd = "bash '" + sh.string() + "' >'" + (dir / "reply.txt").string() + "' 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "reply.txt");
  return slurp(dir / "reply.txt");
}

TEST(CliConventions, CompletionFromTheOptionTablesAndTheRegistry) {
  const auto dir = fresh_dir("conv-completion");
  auto r = run_cli("completion bash", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const fs::path script = dir / "foresight.bash";
  std::ofstream(script) << r.out;
  EXPECT_EQ(std::system(("bash -n '" + script.string() + "'").c_str()), 0);
  EXPECT_THAT(bash_complete(script, "foresight val", 1, dir), HasSubstr("validate"));
  const std::string run_opts = bash_complete(script, "foresight run x.json --tr", 3, dir);
  EXPECT_THAT(run_opts, HasSubstr("--trials"));
  EXPECT_THAT(run_opts, Not(HasSubstr("--experiment")));  // positional, not an option
  EXPECT_THAT(bash_complete(script, "foresight track --estimator u", 3, dir), HasSubstr("ukf"));
  EXPECT_THAT(bash_complete(script, "foresight plan --planner sip", 3, dir), HasSubstr("sipp"));
  EXPECT_THAT(bash_complete(script, "foresight completion ", 2, dir), HasSubstr("zsh"));
  r = run_cli("completion zsh", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("#compdef foresight\n", 0), 0u);
  EXPECT_THAT(r.out, HasSubstr("'--trials[trials per configuration (overrides the file)]:trials: '"));
  EXPECT_THAT(r.out, HasSubstr("'(-o --out)'{-o,--out}'[results directory]:out:_files -/'"));
  if (std::system("command -v zsh >/dev/null 2>&1") == 0) {
    std::ofstream(dir / "_foresight") << r.out;
    EXPECT_EQ(std::system(("zsh -n '" + (dir / "_foresight").string() + "'").c_str()), 0);
  }
  EXPECT_EQ(run_cli("completion fish", dir).status, 2);
}

TEST(CliConventions, CalibrationFigureForProbabilityMethods) {
  const auto dir = fresh_dir("conv-calibration");
  auto doc = json::parse(slurp(kTiny));
  doc["methods"] = json::parse(R"([
    {"label": "UKF chance SIPP", "estimator": "ukf", "risk": {"type": "chance", "horizon": 4}, "planner": "sipp"},
    {"label": "UKF bounded", "estimator": "ukf", "risk": {"type": "chance", "horizon": 4, "epsilon": 1.0},
     "planner": {"type": "risk_bounded", "bound": 0.05}}])");
  doc.erase("tables");  // (they name kTiny's methods)
  std::ofstream(dir / "cal.json") << doc.dump(1);
  ASSERT_EQ(run_cli("run " + q(dir / "cal.json") + " --out " + q(dir / "o") + " --trials 3 -q", dir).status, 0);
  auto r = run_cli("plot " + q(dir / "o") + " --list", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("calibration\tCalibration\t"));
  r = run_cli("plot " + q(dir / "o") + " --figure calibration --out " + q(dir / "cal.svg"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string svg = slurp(dir / "cal.svg");
  for (const char* text : {"realised", "predicted", "requested bound", "UKF bounded"}) EXPECT_THAT(svg, HasSubstr(text));
  // The gate methods of kTiny have no probability layers: no calibration figure.
  ASSERT_EQ(run_cli("run " + q(kTiny) + " --out " + q(dir / "g") + " --trials 2 -q", dir).status, 0);
  r = run_cli("plot " + q(dir / "g") + " --list", dir);
  EXPECT_THAT(r.out, Not(HasSubstr("calibration\t")));
}

TEST(CliConventions, EveryReportFigureThroughPlotAndInTheReport) {
  const auto dir = fresh_dir("conv-plot");
  ASSERT_EQ(run_cli("run " + q(kTiny) + " --out " + q(dir / "o") + " --trials 2 -q", dir).status, 0);
  auto r = run_cli("plot " + q(dir / "o") + " --list", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  std::vector<std::string> names;
  std::istringstream in(r.out);
  for (std::string line; std::getline(in, line);) names.push_back(line.substr(0, line.find('\t')));
  for (const char* expected : {"failure-rate", "planning-time", "path-length", "planning-time-box", "planning-time-ecdf",
                               "clearance-box", "failure-reasons", "success-budget",
                               "against-dynamic-obstacles-count-failure-rate"})
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  ASSERT_EQ(run_cli("report " + q(dir / "o"), dir).status, 0);
  const std::string html = slurp(dir / "o" / "report.html");
  for (const auto& n : names) {
    EXPECT_THAT(html, HasSubstr("<figure id=\"fig-" + n + "\"><svg")) << n;
    r = run_cli("plot " + q(dir / "o") + " --figure " + n + " --out " + q(dir / (n + ".svg")), dir);
    EXPECT_EQ(r.status, 0) << n << ": " << r.err;
    EXPECT_THAT(slurp(dir / (n + ".svg")), HasSubstr("</svg>")) << n;
  }
  // A PNG at a size and DPI: 4 x 2.5 in at 150 dpi = 600 x 375 pixels.
  r = run_cli("plot " + q(dir / "o") + " --figure planning-time-box --out " + q(dir / "box.png") +
                  " --size 4x2.5in --dpi 150",
              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&image, (dir / "box.png").c_str()));
  EXPECT_EQ(image.width, 600u);
  EXPECT_EQ(image.height, 375u);
  png_image_free(&image);
  r = run_cli("plot " + q(dir / "o") + " --figure planing-time-box --out " + q(dir / "x.pdf"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("did you mean 'planning-time-box'?"));
  EXPECT_FALSE(fs::exists(dir / "x.pdf"));
  // The report's Markdown went through a Markdown library: its tables are tables.
  EXPECT_THAT(html, HasSubstr("<table>"));
  EXPECT_THAT(html, Not(HasSubstr("|---|")));
}

TEST(CliConventions, RenderTakesSizeDpiTicksAndPdf) {
  const auto dir = fresh_dir("conv-render");
  ASSERT_EQ(run_cli("run " + q(kTiny) + " --out " + q(dir / "o") + " --trials 1 --record 1 -q", dir).status, 0);
  auto r = run_cli("render " + q(dir / "o") + " --trial 0 --out " + q(dir / "f.png") + " --size 320x240 --dpi 192 --ticks 2:8",
                   dir);
  ASSERT_EQ(r.status, 0) << r.err;
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&image, (dir / "f.png").c_str()));
  EXPECT_EQ(image.width, 640u);
  EXPECT_EQ(image.height, 480u);
  png_image_free(&image);
  r = run_cli("render " + q(dir / "o") + " --trial 0 --out " + q(dir / "f.svg") + " --ticks 2:8", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string svg = slurp(dir / "f.svg");
  EXPECT_THAT(svg, HasSubstr("ticks 2–8"));
  EXPECT_THAT(svg, HasSubstr("at tick 2, 4, 6, 8 (fainter: earlier)"));
  EXPECT_THAT(svg, HasSubstr("opacity=\"0.2\""));  // the earliest snapshot is the faintest
  r = run_cli("render " + q(dir / "o") + " --trial 0 --out " + q(dir / "f.pdf"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(slurp(dir / "f.pdf").rfind("%PDF-", 0), 0u);
  for (const char* bad : {"--ticks 8:2", "--ticks x", "--size 10", "--dpi 0"}) {
    r = run_cli("render " + q(dir / "o") + " --trial 0 --out " + q(dir / "g.png") + " " + bad, dir);
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_FALSE(fs::exists(dir / "g.png")) << bad;
  }
}

}  // namespace
