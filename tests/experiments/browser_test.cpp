// The report in a real browser: Debian's chromium, headless, no display, as
// root in CI (--no-sandbox). Skipped where chromium is not installed
// (tests/packages.txt lists it for tests/run.sh).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "cli.hpp"
#include "png_colours.hpp"

using namespace foresight::testing;
using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

namespace {

std::string chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (fs::exists(p)) return p;
  return "";
}

// Runs chromium headless on `url` with a fresh profile; returns its exit status.
int browse(const std::string& browser, const fs::path& dir, const std::string& what, const std::string& url,
           const fs::path& out) {
  const std::string cmd = "timeout 60 '" + browser +
                          "' --headless --no-sandbox --disable-gpu --disable-background-networking"
                          " --no-first-run --no-default-browser-check --disable-extensions --mute-audio"
                          " --hide-scrollbars --user-data-dir='" +
                          (dir / ("profile-" + std::to_string(std::rand()))).string() + "' " + what + " '" + url +
                          "' >'" + out.string() + "' 2>'" + (dir / "chromium-stderr.txt").string() + "' </dev/null";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(Browser, ReportLoadsWithoutErrorsStepsAndPaints) {
  const std::string browser = chromium();
  if (browser.empty()) GTEST_SKIP() << "chromium is not installed (apt-get install chromium; tests/packages.txt)";
  const auto dir = fresh_dir("browser");
  auto r = run_cli("run '" + source("tests/experiments/data/tiny.json") + "' --out '" + (dir / "out").string() +
                       "' --trials 1 --record 1 -q",
                   dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("report '" + (dir / "out").string() + "'", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string url = "file://" + (dir / "out" / "report.html").string();

  // The page's script ran to its end (it marks #status "drawn"; window.onerror marks "js-error"),
  // and its self-test stepped the viewer 5 ticks from 0.
  const auto dom = dir / "dom.html";
  ASSERT_EQ(browse(browser, dir, "--dump-dom", url + "#selftest=5", dom), 0) << slurp(dir / "chromium-stderr.txt");
  const std::string html = slurp(dom);
  EXPECT_THAT(html, HasSubstr("data-state=\"drawn\""));
  EXPECT_THAT(html, Not(HasSubstr("data-state=\"js-error\"")));
  EXPECT_THAT(html, HasSubstr("selftest tick=5 of"));
  EXPECT_THAT(html, HasSubstr("<ellipse"));  // the viewer drew the estimates
  // The report's pages: every figure of the plot layer inline with its caption, the summary's Markdown as
  // real HTML (cmark-gfm tables), the p-values bounded, the navigation's targets present.
  for (const char* fig : {"fig-failure-rate", "fig-planning-time-box", "fig-planning-time-ecdf", "fig-failure-reasons",
                          "fig-success-budget", "fig-clearance-box"})
    EXPECT_THAT(html, HasSubstr(std::string("<figure id=\"") + fig + "\"><svg")) << fig;
  EXPECT_THAT(html, HasSubstr("<figcaption>"));
  EXPECT_THAT(html, HasSubstr("<table>"));
  EXPECT_THAT(html, Not(HasSubstr("|---|")));
  for (const char* id : {"id=\"tables\"", "id=\"charts\"", "id=\"viewer\""}) EXPECT_THAT(html, HasSubstr(id));

  // A screenshot is not blank.
  const auto shot = dir / "shot.png";
  ASSERT_EQ(browse(browser, dir, "--window-size=1280,1000 --screenshot='" + shot.string() + "'", url, dir / "shot.txt"),
            0)
      << slurp(dir / "chromium-stderr.txt");
  ASSERT_TRUE(fs::exists(shot));
  EXPECT_GT(distinct_png_colours(shot.string()), 20);
}

}  // namespace
