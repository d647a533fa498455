// Reports and figures: plot geometry against hand-computed values, recorded
// episodes (record, replay, determinism), and the report / render commands.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include <png.h>

#include "cli.hpp"
#include "experiments/episode/episode.hpp"
#include "experiments/results/episode_store.hpp"
#include "experiments/report/plot.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/results/recorder.hpp"
#include "experiments/report/report.hpp"
#include "experiments/episode/trial.hpp"
#include "experiments/report/charts.hpp"
#include "png_colours.hpp"

using namespace foresight;
using namespace foresight::experiments;
using namespace foresight::testing;
using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

namespace {

const std::string kTiny = source("tests/experiments/data/tiny.json");
constexpr double kQ95 = 5.991464547107979;  // -2 ln 0.05

TEST(PlotGeometry, NiceAxisCoversTheRangeWithWholeSteps) {
  const Axis a = nice_axis(0, 9.3);
  EXPECT_DOUBLE_EQ(a.lo, 0);
  EXPECT_DOUBLE_EQ(a.hi, 10);
  EXPECT_DOUBLE_EQ(a.step, 2);
  EXPECT_THAT(a.ticks, ::testing::ElementsAre(0, 2, 4, 6, 8, 10));

  const Axis b = nice_axis(0.013, 0.087);  // range 0.074 -> 0.1, step 0.02
  EXPECT_NEAR(b.step, 0.02, 1e-15);
  EXPECT_NEAR(b.lo, 0, 1e-15);
  EXPECT_NEAR(b.hi, 0.1, 1e-15);
  EXPECT_EQ(b.ticks.size(), 6u);

  const Axis c = nice_axis(-3, 47);  // range 50 -> 50, step 10
  EXPECT_DOUBLE_EQ(c.step, 10);
  EXPECT_DOUBLE_EQ(c.lo, -10);
  EXPECT_DOUBLE_EQ(c.hi, 50);
  EXPECT_EQ(c.ticks.size(), 7u);
}

TEST(PlotGeometry, NiceAxisWidensAnEmptyRange) {
  const Axis a = nice_axis(5, 5);  // widened to [2.5, 7.5]: range 5, step 1
  EXPECT_DOUBLE_EQ(a.step, 1);
  EXPECT_DOUBLE_EQ(a.lo, 2);
  EXPECT_DOUBLE_EQ(a.hi, 8);
  const Axis z = nice_axis(0, 0);  // [-1, 1]: range 2, step 0.5
  EXPECT_DOUBLE_EQ(z.lo, -1);
  EXPECT_DOUBLE_EQ(z.hi, 1);
  EXPECT_DOUBLE_EQ(z.step, 0.5);
  const Axis n = nice_axis(std::nan(""), std::nan(""));
  EXPECT_DOUBLE_EQ(n.lo, 0);
  EXPECT_DOUBLE_EQ(n.hi, 1);
}

TEST(PlotGeometry, TickLabelsUseTheStepsDecimals) {
  EXPECT_EQ(tick_label(0.1, 0.02), "0.10");
  EXPECT_EQ(tick_label(-0.0, 1), "0");
  EXPECT_EQ(tick_label(-1e-17, 0.5), "0.0");
  EXPECT_EQ(tick_label(1000, 200), "1000");
}

TEST(PlotGeometry, WhiskerMapsAndClampsTheInterval) {
  const Scale y{0, 10, 250, 50};  // data 0..10 onto pixels 250 (bottom) .. 50 (top)
  EXPECT_DOUBLE_EQ(y(2.5), 200);
  const Whisker w = whisker(100, 2, 12, y, 5);
  EXPECT_DOUBLE_EQ(w.x, 100);
  EXPECT_DOUBLE_EQ(w.y_lo, 210);  // 250 - 2/10 * 200
  EXPECT_DOUBLE_EQ(w.y_hi, 50);   // 12 is clamped to the axis top, 10
  EXPECT_DOUBLE_EQ(w.cap, 5);
  const Whisker v = whisker(0, -1, 5, y, 2);
  EXPECT_DOUBLE_EQ(v.y_lo, 250);
  EXPECT_DOUBLE_EQ(v.y_hi, 150);
}

TEST(PlotGeometry, CovarianceEllipseOfDiagonalAndCorrelatedCovariances) {
  const Ellipse d = covariance_ellipse(4, 0, 1, 0.95);
  EXPECT_NEAR(d.a, std::sqrt(kQ95 * 4), 1e-12);  // 4.8955...
  EXPECT_NEAR(d.b, std::sqrt(kQ95), 1e-12);      // 2.4477...
  EXPECT_NEAR(d.angle, 0, 1e-12);
  const Ellipse t = covariance_ellipse(1, 0, 4, 0.95);  // major axis along y
  EXPECT_NEAR(t.a, std::sqrt(kQ95 * 4), 1e-12);
  EXPECT_NEAR(t.angle, M_PI / 2, 1e-12);
  const Ellipse c = covariance_ellipse(2, 1, 2, 0.95);  // eigenvalues 3 (along (1,1)) and 1
  EXPECT_NEAR(c.a, std::sqrt(3 * kQ95), 1e-12);
  EXPECT_NEAR(c.b, std::sqrt(kQ95), 1e-12);
  EXPECT_NEAR(c.angle, M_PI / 4, 1e-12);
  const Ellipse n = covariance_ellipse(2, -1, 2, 0.5);  // q = 2 ln 2; major axis along (1,-1)
  EXPECT_NEAR(n.a, std::sqrt(3 * 2 * std::log(2.0)), 1e-12);
  EXPECT_NEAR(n.angle, -M_PI / 4, 1e-12);
}

TEST(PlotGeometry, DotChartDrawsOnePointPerFiniteValue) {
  const std::vector<Series> s = {{"A", {1, 2}, {0.5, 1.5}, {1.5, 2.5}}, {"B", {3, std::nan("")}, {2, 0}, {4, 0}}};
  const std::string svg = svg_drawing({520, 300}, [&](Canvas& c, FigureSize size) {
    dot_chart(c, size, {"t", "configuration", "y"}, {"c0", "c1"}, s);
  });
  size_t circles = 0, at = 0;
  while ((at = svg.find("<circle", at)) != std::string::npos) ++circles, ++at;
  EXPECT_EQ(circles, 3u + 2u);  // three finite values, two legend marks
  EXPECT_THAT(svg, HasSubstr(">c0<"));
  EXPECT_THAT(svg, HasSubstr(">B<"));
}

TEST(Episodes, CompressionRoundTrips) {
  const std::string text(10000, 'x');
  const std::string z = deflate_text(text);
  EXPECT_LT(z.size(), text.size() / 10);
  EXPECT_EQ(inflate_text(z), text);
  EXPECT_THROW(inflate_text(z.substr(0, z.size() / 2)), std::runtime_error);
}

TEST(Episodes, ViewerEpisodeTurnsCovariancesIntoEllipses) {
  json e = {{"ticks", {{{"e", {{1, 2, 4, 0, 1}, nullptr}}}}}};
  const json v = viewer_episode(e);
  const json& el = v["ticks"][0]["e"][0];
  EXPECT_DOUBLE_EQ(el[0].get<double>(), 1);
  EXPECT_NEAR(el[2].get<double>(), 4.90, 1e-9);  // sqrt(5.9915 * 4) rounded to 1/100
  EXPECT_NEAR(el[3].get<double>(), 2.45, 1e-9);
  EXPECT_NEAR(el[4].get<double>(), 0, 1e-9);
  EXPECT_TRUE(v["ticks"][0]["e"][1].is_null());
}

// A tiny run with its first trial recorded, shared by the tests below.
fs::path recorded_run(const std::string& name, const std::string& extra = "") {
  const auto dir = fresh_dir(name);
  const auto r = run_cli("run '" + kTiny + "' --out '" + (dir / "out").string() +
                             "' --trials 2 --jobs 2 --record 1 -q " + extra,
                         dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return dir;
}

TEST(Episodes, RunRecordsTracesThatTheRerunReproduces) {
  const auto dir = recorded_run("episodes");
  const std::string db = (dir / "out" / "results.db").string();
  const auto keys = list_episodes(db);
  ASSERT_EQ(keys.size(), 2u * 3u);  // trial 0 of 2 configurations x 3 methods
  for (const auto& k : keys) EXPECT_EQ(k.trial, 0);
  Plugins plugins;
  register_builtin(plugins);
  const ExperimentSpec spec = load_recorded_experiment(db, plugins);
  for (const auto& k : keys) {
    EpisodeTrace trace;
    const TrialResult traced = run_trial(plugins, spec, k.config, k.trial, k.method, &trace);
    const TrialResult plain = run_trial(plugins, spec, k.config, k.trial, k.method);
    EXPECT_EQ(traced.success, plain.success);
    EXPECT_EQ(traced.ticks, plain.ticks);
    EXPECT_EQ(traced.path_length, plain.path_length);
    const auto stored = load_episode(db, k);
    ASSERT_TRUE(stored);
    EXPECT_EQ(*stored, episode_json(trace, traced));
    // One entry per tick run (no_path stops before its tick's move), each with every
    // obstacle's truth and estimate.
    EXPECT_EQ((*stored)["ticks"].size(), static_cast<size_t>(traced.ticks) + (traced.failure == "no_path" ? 1 : 0));
    const json& t0 = (*stored)["ticks"][0];
    EXPECT_EQ(t0["o"].size() / 2, t0["e"].size());
    ASSERT_TRUE(t0.contains("s"));  // the first tick always plans
    if (t0["s"] == "found") {
      ASSERT_GE(t0["p"].size(), 2u);
      EXPECT_EQ(t0["p"][0], (*stored)["start"][0]);
      EXPECT_EQ(t0["p"][1], (*stored)["start"][1]);
    } else {
      EXPECT_TRUE(t0["p"].empty());
    }
    EXPECT_EQ((*stored)["result"]["ticks"], traced.ticks);
  }
}

TEST(Episodes, ReplayChecksTheRecordedRowAndRecordsTheTrial) {
  const auto dir = recorded_run("replay");
  const std::string out = (dir / "out").string();
  auto r = run_cli("replay '" + out + "' --trial 1 --config 1", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  size_t equal = 0, at = 0;
  while ((at = r.out.find("equals the recorded row", at)) != std::string::npos) ++equal, ++at;
  EXPECT_EQ(equal, 3u) << r.out;
  EXPECT_THAT(r.out, HasSubstr("episode recorded"));
  EXPECT_EQ(list_episodes(out + "/results.db").size(), 9u);
  r = run_cli("replay '" + out + "' --trial 1 --config count=6 --method UKF-A*", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("UKF-A*: "));
  EXPECT_THAT(r.out, HasSubstr("episode already recorded"));
}

TEST(Episodes, ReplayAndRenderRejectBadInput) {
  const auto dir = recorded_run("replay-bad");
  const std::string out = (dir / "out").string();
  for (const std::string& args :
       {"replay '" + out + "' --trial 9", "replay '" + out + "' --trial 0 --method nope",
        "replay '" + out + "' --trial 0 --config 7", "replay '" + (dir / "none").string() + "' --trial 0",
        "render '" + out + "' --trial 0 --out '" + (dir / "fig.gif").string() + "'",
        "report '" + (dir / "none").string() + "'",
        "run '" + source("tests/data/tracking_small.json") + "' --out '" + (dir / "study").string() + "' --record 1"}) {
    const auto r = run_cli(args, dir);
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "fig.gif"));
  EXPECT_FALSE(fs::exists(dir / "study" / "results.db"));
}

TEST(Report, IsOneSelfContainedPageWithChartsAndEpisodes) {
  const auto dir = recorded_run("report");
  const auto out = dir / "out";
  const auto r = run_cli("report '" + out.string() + "'", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("6 episode(s) inlined"));
  const std::string html = slurp(out / "report.html");
  EXPECT_THAT(html, HasSubstr("<svg"));
  EXPECT_THAT(html, HasSubstr("Failure rate, %"));
  EXPECT_THAT(html, HasSubstr("Against dynamic obstacles count"));  // the pointer made readable
  EXPECT_THAT(html, HasSubstr("id=\"episodes\""));
  EXPECT_THAT(html, HasSubstr("<h3>count=2</h3>"));  // summary.md through cmark-gfm
  // Nothing fetched: no external script, style, image or link.
  EXPECT_THAT(html, Not(HasSubstr("<script src")));
  EXPECT_THAT(html, Not(HasSubstr("<link")));
  EXPECT_THAT(html, Not(HasSubstr("https://")));
  EXPECT_FALSE(fs::exists(out / "report.html.tmp"));
}

TEST(Report, UsesComparisonsAndBootstrapIntervalsWhenPresent) {
  const auto dir = recorded_run("report-stats");
  const auto out = dir / "out";
  json s = json::parse(slurp(out / "summary.json"));
  s["groups"][0]["planning_time_ms_mean_ci95"] = {0.001, 0.002};
  s["comparisons"] = json::array({{{"config", 0}, {"a", "A*"}, {"b", "UKF-A*"},
                                   {"failure", {{"n", 2}, {"a_only", 1}, {"b_only", 0}, {"p", 0.5}, {"p_holm", 0.004},
                                                {"odds_ratio", 3.0}}},
                                   {"planning_time_ms", {{"n", 2}, {"median_diff", 0.1}, {"p", 0.3}, {"p_holm", 0.6},
                                                         {"rank_biserial", 0.2}}}}});
  std::ofstream(out / "summary.json") << s.dump();
  const auto r = run_cli("report '" + out.string() + "'", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string html = slurp(out / "report.html");
  EXPECT_THAT(html, HasSubstr("Paired comparisons"));
  EXPECT_THAT(html, HasSubstr("0.004 **"));
  EXPECT_THAT(html, HasSubstr("1 / 0"));
}

TEST(Report, TrackingStudyShowsRmseNeesAndTime) {
  const auto dir = fresh_dir("report-tracking");
  auto r = run_cli("run '" + source("tests/data/tracking_small.json") + "' --out '" + (dir / "out").string() +
                       "' --trials 2 -q",
                   dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("report '" + (dir / "out").string() + "'", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string html = slurp(dir / "out" / "report.html");
  EXPECT_THAT(html, HasSubstr("linear: RMSE against horizon"));
  EXPECT_THAT(html, HasSubstr("NEES by scenario"));
  EXPECT_THAT(html, HasSubstr("95 % chi-square band"));
  EXPECT_THAT(html, HasSubstr("fig-tracking-error-linear"));  // error and NEES against time
  EXPECT_THAT(html, HasSubstr("fig-tracking-nees-linear"));
  EXPECT_THAT(html, HasSubstr("Time per update"));
}

TEST(Render, WritesSvgAndPngFigures) {
  const auto dir = recorded_run("render");
  const auto out = dir / "out";
  // Trial 0 is recorded; trial 1 is re-run.
  for (const std::string& trial : std::vector<std::string>{"0", "1"}) {
    auto r = run_cli("render '" + out.string() + "' --trial " + trial + " --config 1 --methods A*,UKF-A* --out '" +
                         (dir / ("fig" + trial + ".svg")).string() + "'",
                     dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const std::string svg = slurp(dir / ("fig" + trial + ".svg"));
    EXPECT_THAT(svg, HasSubstr("<svg"));
    EXPECT_THAT(svg, HasSubstr("UKF-A* ("));
    EXPECT_THAT(svg, HasSubstr("obstacle tracks"));
  }
  const auto png = dir / "fig.png";
  const auto r = run_cli("render '" + out.string() + "' --trial 0 --out '" + png.string() + "'", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_GT(distinct_png_colours(png.string()), 6);
}

}  // namespace
