// The plot layer: number formats and chart statistics against hand-computed
// values, and figure files at a requested size: a PDF's page size (its
// MediaBox) and text (pdftotext where poppler-utils is installed), a PNG's
// pixels at a DPI, SVG's width and height.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <png.h>

#include <cmath>
#include <regex>

#include "cli.hpp"
#include "core/error.hpp"
#include "experiments/report/charts.hpp"
#include "experiments/report/figure.hpp"
#include "experiments/report/figures.hpp"
#include "experiments/analysis/format.hpp"
#include "experiments/results/tidy.hpp"

using namespace foresight;
using namespace foresight::experiments;
using namespace foresight::testing;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

TEST(Format, SignificantDigits) {
  EXPECT_EQ(sig(0.000123456), "0.000123");
  EXPECT_EQ(sig(1234.6), "1235");  // whole digits are kept, not rounded to 1230
  EXPECT_EQ(sig(12.345), "12.3");
  EXPECT_EQ(sig(9.996), "10");
  EXPECT_EQ(sig(1.2), "1.2");
  EXPECT_EQ(sig(0), "0");
  EXPECT_EQ(sig(-0.5), "-0.5");
  EXPECT_EQ(sig(2.5e7), "2.50e+07");
  EXPECT_EQ(sig(std::nan("")), "–");
}

TEST(Format, DurationsGetTheirUnit) {
  EXPECT_EQ(duration_ms(0.00085), "850 ns");
  EXPECT_EQ(duration_ms(0.0123), "12.3 µs");
  EXPECT_EQ(duration_ms(4.5612), "4.56 ms");
  EXPECT_EQ(duration_ms(1234), "1.23 s");
  EXPECT_EQ(duration_ms(0.9999996), "1 ms");  // 999.9996 µs rounds up to the next unit
  EXPECT_EQ(duration_ms(0), "0 ms");
  EXPECT_STREQ(time_unit(0.5).name, "µs");
}

TEST(Format, PValuesAreBoundedAtTheTablesPrecision) {
  EXPECT_EQ(p_value(0.0000123), "< 0.001");
  EXPECT_EQ(p_value(0.00099), "< 0.001");
  EXPECT_EQ(p_value(0.001), "0.001");
  EXPECT_EQ(p_value(0.0123), "0.012");
  EXPECT_EQ(p_value(1), "1.000");
  EXPECT_EQ(p_value(std::nan("")), "–");
}

TEST(Charts, TukeyBoxOfKnownValues) {
  // 1..9 and 100: type-7 quartiles 3.25 and 7.75 (h = 9 p), IQR 4.5, upper fence 14.5.
  const BoxStats b = box_stats({1, 2, 3, 4, 5, 6, 7, 8, 9, 100, std::nan("")});
  EXPECT_EQ(b.n, 10u);
  EXPECT_DOUBLE_EQ(b.q1, 3.25);
  EXPECT_DOUBLE_EQ(b.median, 5.5);
  EXPECT_DOUBLE_EQ(b.q3, 7.75);
  EXPECT_DOUBLE_EQ(b.lo, 1);
  EXPECT_DOUBLE_EQ(b.hi, 9);
  ASSERT_EQ(b.outliers.size(), 1u);
  EXPECT_DOUBLE_EQ(b.outliers[0], 100);
  EXPECT_EQ(box_stats({}).n, 0u);
}

TEST(Charts, LogAxesWhereValuesSpanDecades) {
  EXPECT_FALSE(wants_log({1, 50, 99}, LogScale::Auto));
  EXPECT_TRUE(wants_log({0.01, 0.02, 5}, LogScale::Auto));
  EXPECT_FALSE(wants_log({0, -1, 1000}, LogScale::Auto));  // one positive value: nothing spans
  EXPECT_TRUE(wants_log({1, 2}, LogScale::Always));
  // A log chart's ticks are decades with their units: the SVG holds "10 µs" and "1 ms".
  const FigureSize size{400, 250};
  const std::string svg = svg_drawing(size, [](Canvas& c, FigureSize s) {
    dot_chart(c, s, {"t", "x", "time", true}, {"a", "b"}, {{"m", {0.01, 2}, {0.008, 1.5}, {0.012, 2.5}}});
  });
  EXPECT_THAT(svg, HasSubstr(">10 µs<"));
  EXPECT_THAT(svg, HasSubstr(">1 ms<"));
  EXPECT_THAT(svg, HasSubstr("(log scale)"));
  EXPECT_THAT(svg, HasSubstr("stroke=\"#0072b2\""));  // the whisker takes its series' colour
}

TEST(Charts, AxisNamesAndSlugs) {
  EXPECT_EQ(axis_name("/world/dynamic_obstacles/count", {}), "dynamic obstacles count");
  EXPECT_EQ(axis_name("/methods/1/risk/horizon", {"A*", "UKF-A*"}), "UKF-A* risk horizon");
  EXPECT_EQ(axis_name("/sensor/noise_std", {}), "sensor noise std");
  EXPECT_EQ(slug("Bounce, r=0.5"), "bounce-r-0-5");
  EXPECT_EQ(axis_column("/world/dynamic_obstacles/count", 1), "count");
  EXPECT_EQ(axis_column("/world/dynamic_obstacles/count", 2), "dynamic_obstacles_count");
}

TEST(Figure, SizesWithUnitsAndBadSizes) {
  const FigureSize a = parse_size("640x400", "--size");
  EXPECT_DOUBLE_EQ(a.width, 640);
  EXPECT_DOUBLE_EQ(a.height, 400);
  const FigureSize b = parse_size("6.5x4in", "--size");
  EXPECT_DOUBLE_EQ(b.width, 624);
  EXPECT_DOUBLE_EQ(b.height, 384);
  EXPECT_NEAR(parse_size("254x127mm", "--size").width, 960, 1e-9);
  for (const char* bad : {"640", "0x400", "-5x4", "640x400furlong", "10x10", "99999x10", "axb"})
    EXPECT_THROW(parse_size(bad, "--size"), InputError) << bad;
  EXPECT_DOUBLE_EQ(parse_dpi("300", "--dpi"), 300);
  EXPECT_THROW(parse_dpi("0", "--dpi"), InputError);
  EXPECT_THROW(parse_dpi("300dpi", "--dpi"), InputError);
}

DrawFn sample_chart() {
  return [](Canvas& c, FigureSize s) {
    line_chart(c, s, {"Failure rate against count", "dynamic obstacles count", "failure rate, %"}, {10, 20, 40},
               {{"A*", {5, 10, 30}, {2, 6, 22}, {9, 15, 38}}, {"UKF-A*", {1, 4, 12}, {0, 2, 8}, {3, 7, 17}}});
  };
}

// The /MediaBox [x0 y0 x1 y1] of a PDF's (first) page.
std::vector<double> media_box(const std::string& pdf) {
  std::smatch m;
  const std::regex re(R"(/MediaBox\s*\[\s*([-0-9.]+)\s+([-0-9.]+)\s+([-0-9.]+)\s+([-0-9.]+)\s*\])");
  if (!std::regex_search(pdf, m, re)) return {};
  return {std::stod(m[1]), std::stod(m[2]), std::stod(m[3]), std::stod(m[4])};
}

TEST(Figure, PdfHasTheRequestedPageSizeAndText) {
  const auto dir = fresh_dir("figure-pdf");
  const auto pdf = dir / "chart.pdf";
  write_drawing(pdf.string(), parse_size("6.5x4in", "--size"), 96, sample_chart());
  const std::string bytes = slurp(pdf);
  ASSERT_EQ(bytes.rfind("%PDF-", 0), 0u);
  const auto box = media_box(bytes);
  ASSERT_EQ(box.size(), 4u);
  EXPECT_NEAR(box[2] - box[0], 6.5 * 72, 0.01);  // points
  EXPECT_NEAR(box[3] - box[1], 4 * 72, 0.01);
  EXPECT_THAT(bytes, HasSubstr("/Font"));  // text is text, with its font embedded
  EXPECT_FALSE(fs::exists(pdf.string() + ".tmp"));
  if (std::system("command -v pdftotext >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "pdftotext (poppler-utils, tests/packages.txt) is not installed: the text itself is not checked";
  const auto txt = dir / "chart.txt";
  ASSERT_EQ(std::system(("pdftotext '" + pdf.string() + "' '" + txt.string() + "'").c_str()), 0);
  const std::string text = slurp(txt);
  EXPECT_THAT(text, HasSubstr("Failure rate against count"));
  EXPECT_THAT(text, HasSubstr("UKF-A*"));
  EXPECT_THAT(text, HasSubstr("dynamic obstacles count"));
}

TEST(Figure, PngPixelsFollowTheDpiAndSvgKeepsTheSize) {
  const auto dir = fresh_dir("figure-png");
  const FigureSize size{400, 250};
  for (const double dpi : {96.0, 192.0}) {
    const auto png = dir / ("chart-" + std::to_string(static_cast<int>(dpi)) + ".png");
    write_drawing(png.string(), size, dpi, sample_chart());
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    ASSERT_TRUE(png_image_begin_read_from_file(&image, png.c_str()));
    EXPECT_EQ(image.width, static_cast<unsigned>(400 * dpi / 96));
    EXPECT_EQ(image.height, static_cast<unsigned>(250 * dpi / 96));
    png_image_free(&image);
  }
  const auto svg = dir / "chart.svg";
  write_drawing(svg.string(), size, 96, sample_chart());
  const std::string text = slurp(svg);
  EXPECT_THAT(text, HasSubstr("width=\"400\" height=\"250\""));
  EXPECT_THAT(text, HasSubstr(">UKF-A*<"));
  EXPECT_THROW(write_drawing((dir / "chart.jpg").string(), size, 96, sample_chart()), InputError);
}

}  // namespace
