// Charts for papers and the report, drawn on a Canvas of any size
// (experiments/report/figure.hpp writes them as SVG, PDF or PNG).
//
// Value axes become logarithmic (decades, with 2 and 5 between when they
// span less than three) where positive values span more than two decades,
// so that one slow method does not flatten the others to zero; time axes
// label their ticks with units (format.hpp: "10 µs", "1 ms"). Intervals
// are whiskers in their series' colour, the series of a category offset
// side by side. Box plots follow Tukey: the box from the lower to the upper
// quartile (type-7 quantiles, linear interpolation), the median line,
// whiskers to the furthest values within 1.5 IQR of the box, points beyond.
// An ECDF steps up 1/n at every value: F(x) = #{v <= x} / n.
#pragma once

#include <string>
#include <vector>

#include "experiments/report/plot.hpp"
#include "experiments/report/figure.hpp"

namespace foresight::experiments {

/// Titles of a chart. `time_ms`: the value axis holds milliseconds; ticks get units.
struct ChartText {
  std::string title, xlabel, ylabel;
  bool time_ms = false;
};

/// When a value axis is logarithmic.
enum class LogScale { Auto, Never, Always };

/// Auto: true when the positive finite values span more than two decades.
bool wants_log(const std::vector<double>& values, LogScale mode);

/// Points with interval whiskers per category (x) and series (colour).
void dot_chart(Canvas& c, FigureSize size, const ChartText& text, const std::vector<std::string>& categories,
               const std::vector<Series>& series, LogScale log = LogScale::Auto);

struct LineChartOptions {
  std::pair<double, double> band{0, 0};  // a shaded horizontal reference band when first < second
  LogScale log_x = LogScale::Never, log_y = LogScale::Auto;
  bool steps = false;                    // a step function (ECDF-like) instead of straight segments
  bool markers = true;
  std::vector<std::string> xlabels;      // categorical x: label of x[i]
};

/// Lines against x, one per series, with interval whiskers.
void line_chart(Canvas& c, FigureSize size, const ChartText& text, const std::vector<double>& x,
                const std::vector<Series>& series, const LineChartOptions& options = {});

/// Values of one series per category.
struct Sample {
  std::string label;
  std::vector<std::vector<double>> values;  // per category
};

struct BoxStats {
  double q1 = 0, median = 0, q3 = 0, lo = 0, hi = 0;  // lo, hi: the whiskers' ends
  std::vector<double> outliers;
  size_t n = 0;
};
/// Tukey's box of `v` (finite values only; n = 0 when none).
BoxStats box_stats(std::vector<double> v);
/// The type-7 quantile of sorted values.
double quantile_sorted(const std::vector<double>& sorted, double p);

/// Box plots per category and series.
void box_chart(Canvas& c, FigureSize size, const ChartText& text, const std::vector<std::string>& categories,
               const std::vector<Sample>& samples, LogScale log = LogScale::Auto);

/// Empirical CDFs, one per series (values pooled: samples[i].values[0]).
void ecdf_chart(Canvas& c, FigureSize size, const ChartText& text, const std::vector<Sample>& samples,
                LogScale log = LogScale::Auto);

/// Stacked bars: per category, one segment per stack (values >= 0).
struct Stack {
  std::string label, color;
  std::vector<double> values;  // per category
};
void stacked_bars(Canvas& c, FigureSize size, const ChartText& text, const std::vector<std::string>& categories,
                  const std::vector<Stack>& stacks);

}  // namespace foresight::experiments
