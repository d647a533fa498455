// Plot geometry and a small drawing abstraction for reports and figures
// (docs/report.md).
//
// Axes get "nice" ticks: steps of 1, 2 or 5 times a power of ten, the range
// widened to whole steps (P. S. Heckbert, "Nice numbers for graph labels",
// Graphics Gems, 1990). A 2x2 covariance C = V diag(l1, l2) V^T with
// l1 >= l2 draws as the ellipse {x : x^T C^-1 x <= q}, q the chi-square
// quantile of probability p with 2 degrees of freedom, q = -2 ln(1 - p):
// semi-axes sqrt(q l1), sqrt(q l2), the major axis at angle
// 0.5 atan2(2 c_xy, c_xx - c_yy) from the x axis.
// A Canvas draws in pixels (y down); SvgCanvas writes SVG text, the Cairo
// canvases of experiments/report/figure.cpp paint PDF and PNG; the charts
// are in experiments/report/charts.hpp.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace foresight::experiments {

/// A linear axis: [lo, hi] covered by ticks lo, lo + step, ..., hi.
struct Axis {
  double lo = 0, hi = 1, step = 0.5;
  std::vector<double> ticks;
};

/// The nice axis covering [lo, hi] with at most about `target` intervals
/// (NaNs ignored; an empty or single-value range is widened around it).
Axis nice_axis(double lo, double hi, int target = 5);

/// A tick's label: as many decimals as the step needs, no "-0".
std::string tick_label(double v, double step);

/// Maps [d0, d1] onto [p0, p1] (pixels; p1 < p0 for a y axis).
struct Scale {
  double d0 = 0, d1 = 1, p0 = 0, p1 = 1;
  double operator()(double v) const { return p0 + (v - d0) / (d1 - d0) * (p1 - p0); }
};

/// An interval whisker in pixels: the line from `lo` to `hi` (clamped to the
/// axis range) and caps of half-width `cap` at both ends.
struct Whisker {
  double x, y_lo, y_hi, cap;
};
Whisker whisker(double x, double lo, double hi, const Scale& y, double cap);

/// The p-probability ellipse of a 2x2 covariance (c_xx, c_xy, c_yy).
struct Ellipse {
  double a = 0, b = 0;  // semi-axes, a >= b, in the covariance's units
  double angle = 0;     // radians, of the a axis from the x axis towards y
};
Ellipse covariance_ellipse(double cxx, double cxy, double cyy, double p = 0.95);

struct Style {
  std::string stroke = "none", fill = "none";  // "#rrggbb" or "none"
  double width = 1, opacity = 1;
  bool dashed = false;
};

class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual void rect(double x, double y, double w, double h, const Style& s) = 0;
  virtual void line(double x0, double y0, double x1, double y1, const Style& s) = 0;
  virtual void polyline(const std::vector<std::pair<double, double>>& pts, const Style& s) = 0;
  virtual void circle(double cx, double cy, double r, const Style& s) = 0;
  /// rx along the direction `angle` (radians, y down).
  virtual void ellipse(double cx, double cy, double rx, double ry, double angle, const Style& s) = 0;
  /// anchor: 's' start, 'm' middle, 'e' end.
  virtual void text(double x, double y, const std::string& t, double size, char anchor,
                    const std::string& color = "#222222", bool vertical = false) = 0;
};

/// Writes an <svg> element of width x height pixels.
class SvgCanvas : public Canvas {
 public:
  SvgCanvas(double width, double height);
  void rect(double x, double y, double w, double h, const Style& s) override;
  void line(double x0, double y0, double x1, double y1, const Style& s) override;
  void polyline(const std::vector<std::pair<double, double>>& pts, const Style& s) override;
  void circle(double cx, double cy, double r, const Style& s) override;
  void ellipse(double cx, double cy, double rx, double ry, double angle, const Style& s) override;
  void text(double x, double y, const std::string& t, double size, char anchor,
            const std::string& color = "#222222", bool vertical = false) override;
  /// Raw SVG markup added as is.
  void raw(const std::string& markup) { body_ += markup; }
  std::string str() const;

 private:
  double w_, h_;
  std::string body_;
};

/// Escapes &, <, >, " for HTML and SVG text.
std::string xml_escape(const std::string& s);

/// The colour of series i (a fixed palette, colour-blind safe: Okabe-Ito).
const std::string& series_color(size_t i);

/// One series of a chart: a label, values per category or x, 95 % interval bounds (NaN: none).
struct Series {
  std::string label;
  std::vector<double> y, lo, hi;
};

}  // namespace foresight::experiments
