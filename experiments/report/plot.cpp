#include "experiments/report/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/chi2.hpp"
#include "core/escape.hpp"

namespace foresight::experiments {

namespace {
double nice_number(double x, bool round) {
  const double e = std::floor(std::log10(x));
  const double f = x / std::pow(10.0, e);
  double n;
  if (round) n = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
  else n = f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10;
  return n * std::pow(10.0, e);
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  std::string s = b;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

std::string style_attrs(const Style& s) {
  std::string a = " stroke=\"" + s.stroke + "\" fill=\"" + s.fill + "\"";
  if (s.stroke != "none") a += " stroke-width=\"" + num(s.width) + "\"";
  if (s.opacity < 1) a += " opacity=\"" + num(s.opacity) + "\"";
  if (s.dashed) a += " stroke-dasharray=\"4 3\"";
  return a;
}

}  // namespace

Axis nice_axis(double lo, double hi, int target) {
  if (!std::isfinite(lo) && !std::isfinite(hi)) lo = 0, hi = 1;
  if (!std::isfinite(lo)) lo = hi;
  if (!std::isfinite(hi)) hi = lo;
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo < 1e-12 * std::max(1.0, std::fabs(hi))) {
    const double pad = lo == 0 ? 1 : std::fabs(lo) * 0.5;
    lo -= pad;
    hi += pad;
  }
  Axis ax;
  const double range = nice_number(hi - lo, false);
  ax.step = nice_number(range / std::max(1, target), true);
  ax.lo = std::floor(lo / ax.step + 1e-9) * ax.step;
  ax.hi = std::ceil(hi / ax.step - 1e-9) * ax.step;
  const int n = static_cast<int>(std::lround((ax.hi - ax.lo) / ax.step));
  for (int i = 0; i <= n; ++i) {
    double t = ax.lo + i * ax.step;
    if (std::fabs(t) < ax.step * 1e-9) t = 0;
    ax.ticks.push_back(t);
  }
  return ax;
}

std::string tick_label(double v, double step) {
  const int digits = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  std::string s = b;
  if (s.find_first_not_of("-0.") == std::string::npos) s = digits ? "0." + std::string(static_cast<size_t>(digits), '0') : "0";
  return s;
}

Whisker whisker(double x, double lo, double hi, const Scale& y, double cap) {
  const double a = std::min(y.d0, y.d1), b = std::max(y.d0, y.d1);
  return {x, y(std::clamp(lo, a, b)), y(std::clamp(hi, a, b)), cap};
}

Ellipse covariance_ellipse(double cxx, double cxy, double cyy, double p) {
  const double q = chi2_quantile(p, 2);
  const double mean = 0.5 * (cxx + cyy);
  const double d = std::sqrt(0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy);
  const double l1 = std::max(0.0, mean + d), l2 = std::max(0.0, mean - d);
  return {std::sqrt(q * l1), std::sqrt(q * l2), 0.5 * std::atan2(2 * cxy, cxx - cyy)};
}

// XML text and attributes: entities, and the control characters XML 1.0
// forbids replaced (core/escape.hpp).
std::string xml_escape(const std::string& s) { return html_escape(s); }

const std::string& series_color(size_t i) {
  static const std::vector<std::string> palette = {"#0072b2", "#d55e00", "#009e73", "#cc79a7",
                                                   "#e69f00", "#56b4e9", "#f0e442", "#000000"};
  return palette[i % palette.size()];
}

SvgCanvas::SvgCanvas(double width, double height) : w_(width), h_(height) {}

void SvgCanvas::rect(double x, double y, double w, double h, const Style& s) {
  body_ += "<rect x=\"" + num(x) + "\" y=\"" + num(y) + "\" width=\"" + num(w) + "\" height=\"" + num(h) +
           "\"" + style_attrs(s) + "/>";
}
void SvgCanvas::line(double x0, double y0, double x1, double y1, const Style& s) {
  body_ += "<line x1=\"" + num(x0) + "\" y1=\"" + num(y0) + "\" x2=\"" + num(x1) + "\" y2=\"" + num(y1) +
           "\"" + style_attrs(s) + "/>";
}
void SvgCanvas::polyline(const std::vector<std::pair<double, double>>& pts, const Style& s) {
  if (pts.empty()) return;
  body_ += "<polyline points=\"";
  for (const auto& [x, y] : pts) body_ += num(x) + "," + num(y) + " ";
  body_ += "\"" + style_attrs(s) + " stroke-linejoin=\"round\" stroke-linecap=\"round\"/>";
}
void SvgCanvas::circle(double cx, double cy, double r, const Style& s) {
  body_ += "<circle cx=\"" + num(cx) + "\" cy=\"" + num(cy) + "\" r=\"" + num(r) + "\"" + style_attrs(s) + "/>";
}
void SvgCanvas::ellipse(double cx, double cy, double rx, double ry, double angle, const Style& s) {
  body_ += "<ellipse cx=\"0\" cy=\"0\" rx=\"" + num(rx) + "\" ry=\"" + num(ry) + "\" transform=\"translate(" +
           num(cx) + " " + num(cy) + ") rotate(" + num(angle * 180.0 / M_PI) + ")\"" + style_attrs(s) + "/>";
}
void SvgCanvas::text(double x, double y, const std::string& t, double size, char anchor,
                     const std::string& color, bool vertical) {
  const char* a = anchor == 'm' ? "middle" : anchor == 'e' ? "end" : "start";
  body_ += "<text x=\"" + num(x) + "\" y=\"" + num(y) + "\" font-size=\"" + num(size) +
           "\" font-family=\"sans-serif\" text-anchor=\"" + a + "\" fill=\"" + color + "\"";
  if (vertical) body_ += " transform=\"rotate(-90 " + num(x) + " " + num(y) + ")\"";
  body_ += ">" + xml_escape(t) + "</text>";
}
std::string SvgCanvas::str() const {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(w_) + "\" height=\"" + num(h_) +
         "\" viewBox=\"0 0 " + num(w_) + " " + num(h_) + "\">" + body_ + "</svg>";
}

}  // namespace foresight::experiments
