#include "experiments/report/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/chi2.hpp"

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

// A value for a tooltip: four significant digits.
std::string sig(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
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

std::string xml_escape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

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

namespace {
constexpr double kW = 520, kH = 300, kLeft = 62, kRight = 12, kTop = 28, kBottom = 62;

// Frame, y ticks and grid lines, titles; returns the y scale.
Scale frame(SvgCanvas& c, const std::string& title, const std::string& ylabel, const Axis& ay,
            bool log_y) {
  const Style grid{"#dddddd", "none", 1};
  const Scale y{ay.lo, ay.hi, kH - kBottom, kTop};
  for (double t : ay.ticks) {
    c.line(kLeft, y(t), kW - kRight, y(t), grid);
    const std::string label = log_y ? tick_label(std::pow(10.0, t), std::pow(10.0, t) < 1 ? std::pow(10.0, t) : 1)
                                    : tick_label(t, ay.step);
    c.text(kLeft - 5, y(t) + 4, label, 11, 'e');
  }
  c.line(kLeft, kTop, kLeft, kH - kBottom, {"#444444"});
  c.line(kLeft, kH - kBottom, kW - kRight, kH - kBottom, {"#444444"});
  c.text(kW / 2, 16, title, 13, 'm', "#111111");
  c.text(14, (kTop + kH - kBottom) / 2, ylabel, 11, 'm', "#222222", true);
  return y;
}

void legend(SvgCanvas& c, const std::vector<Series>& series) {
  double x = kLeft;
  for (size_t s = 0; s < series.size(); ++s) {
    c.rect(x, kH - 16, 10, 10, {"none", series_color(s)});
    c.text(x + 14, kH - 7, series[s].label, 11, 's');
    x += 24 + 7.0 * static_cast<double>(series[s].label.size());
  }
}

void extend(double& lo, double& hi, double v) {
  if (!std::isfinite(v)) return;
  lo = std::min(lo, v);
  hi = std::max(hi, v);
}

void draw_whisker(SvgCanvas& c, const Whisker& w) {
  const Style s{"#222222", "none", 1.2};
  c.line(w.x, w.y_lo, w.x, w.y_hi, s);
  c.line(w.x - w.cap, w.y_lo, w.x + w.cap, w.y_lo, s);
  c.line(w.x - w.cap, w.y_hi, w.x + w.cap, w.y_hi, s);
}
}  // namespace

std::string bar_chart(const std::string& title, const std::string& ylabel,
                      const std::vector<std::string>& categories, const std::vector<Series>& series) {
  double lo = 0, hi = 0;
  for (const auto& s : series)
    for (size_t i = 0; i < s.y.size(); ++i) {
      extend(lo, hi, s.y[i]);
      if (i < s.hi.size()) extend(lo, hi, s.hi[i]);
    }
  const Axis ay = nice_axis(lo, hi > lo ? hi : lo + 1);
  SvgCanvas c(kW, kH);
  const Scale y = frame(c, title, ylabel, ay, false);
  const double group = (kW - kLeft - kRight) / std::max<double>(1, static_cast<double>(categories.size()));
  const double bar = std::min(40.0, 0.8 * group / std::max<double>(1, static_cast<double>(series.size())));
  for (size_t k = 0; k < categories.size(); ++k) {
    const double g0 = kLeft + group * static_cast<double>(k);
    const double x0 = g0 + 0.5 * (group - bar * static_cast<double>(series.size()));
    for (size_t s = 0; s < series.size(); ++s) {
      const double v = k < series[s].y.size() ? series[s].y[k] : std::nan("");
      const double x = x0 + bar * static_cast<double>(s);
      if (!std::isfinite(v)) {
        c.text(x + bar / 2, y(0) - 3, "–", 11, 'm');
        continue;
      }
      const double top = y(std::max(v, 0.0)), base = y(std::min(v, 0.0));
      c.raw("<g><title>" + xml_escape(series[s].label + " · " + categories[k] + ": " + sig(v)) + "</title>");
      c.rect(x + 1, top, bar - 2, std::max(0.5, base - top), {"none", series_color(s)});
      c.raw("</g>");
      const double wl = k < series[s].lo.size() ? series[s].lo[k] : std::nan("");
      const double wh = k < series[s].hi.size() ? series[s].hi[k] : std::nan("");
      if (std::isfinite(wl) && std::isfinite(wh)) draw_whisker(c, whisker(x + bar / 2, wl, wh, y, bar / 4));
    }
    std::string label = categories[k];
    const size_t max_chars = static_cast<size_t>(std::max(4.0, group / 6.0));
    if (label.size() > max_chars) label = label.substr(0, max_chars - 1) + "…";
    c.raw("<g><title>" + xml_escape(categories[k]) + "</title>");
    c.text(g0 + group / 2, kH - kBottom + 15, label, 10, 'm');
    c.raw("</g>");
  }
  legend(c, series);
  return c.str();
}

std::string line_chart(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                       const std::vector<double>& x, const std::vector<Series>& series,
                       const LineOptions& options) {
  const bool log_y = options.log_y;
  const auto band = options.band;
  const bool categorical = !options.xlabels.empty();
  auto tr = [&](double v) { return log_y ? (v > 0 ? std::log10(v) : std::nan("")) : v; };
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& s : series)
    for (size_t i = 0; i < s.y.size(); ++i) {
      extend(lo, hi, tr(s.y[i]));
      if (i < s.lo.size()) extend(lo, hi, tr(s.lo[i]));
      if (i < s.hi.size()) extend(lo, hi, tr(s.hi[i]));
    }
  const bool has_band = band.first < band.second;
  if (has_band) {
    extend(lo, hi, tr(band.first));
    extend(lo, hi, tr(band.second));
  }
  if (!log_y && std::isfinite(lo) && lo > 0 && lo < 0.5 * hi) lo = 0;
  Axis ay = nice_axis(lo, hi);
  if (log_y) {  // whole decades
    ay.lo = std::floor(lo);
    ay.hi = std::max(ay.lo + 1, std::ceil(hi));
    ay.step = std::max(1.0, std::ceil((ay.hi - ay.lo) / 6));
    ay.ticks.clear();
    for (double t = ay.lo; t <= ay.hi + 1e-9; t += ay.step) ay.ticks.push_back(t);
  }
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo;
  for (double v : x) extend(xlo, xhi, v);
  Axis ax = nice_axis(xlo, xhi);
  if (categorical) ax = {xlo - 0.5, xhi + 0.5, 1, {}};
  SvgCanvas c(kW, kH);
  const Scale y = frame(c, title, ylabel, ay, log_y);
  const Scale sx{ax.lo, ax.hi, kLeft + 8, kW - kRight - 8};
  if (has_band) {
    const double top = y(tr(band.second)), bottom = y(tr(band.first));
    c.rect(kLeft + 1, top, kW - kRight - kLeft - 1, bottom - top, {"none", "#8fd18f", 1, 0.35});
  }
  for (double t : ax.ticks) {
    c.line(sx(t), kH - kBottom, sx(t), kH - kBottom + 4, {"#444444"});
    c.text(sx(t), kH - kBottom + 16, tick_label(t, ax.step), 11, 'm');
  }
  for (size_t i = 0; i < options.xlabels.size() && i < x.size(); ++i)
    c.text(sx(x[i]), kH - kBottom + 16, options.xlabels[i], 10, 'm');
  c.text(kW / 2, kH - kBottom + 32, xlabel, 11, 'm');
  for (size_t s = 0; s < series.size(); ++s) {
    std::vector<std::pair<double, double>> pts;
    for (size_t i = 0; i < x.size() && i < series[s].y.size(); ++i) {
      const double v = tr(series[s].y[i]);
      if (!std::isfinite(v)) continue;
      pts.push_back({sx(x[i]), y(v)});
    }
    if (!categorical) c.polyline(pts, {series_color(s), "none", 2});
    for (size_t i = 0; i < x.size() && i < series[s].y.size(); ++i) {
      const double v = tr(series[s].y[i]);
      if (!std::isfinite(v)) continue;
      const double wl = i < series[s].lo.size() ? tr(series[s].lo[i]) : std::nan("");
      const double wh = i < series[s].hi.size() ? tr(series[s].hi[i]) : std::nan("");
      const double dx = categorical ? 6.0 * (static_cast<double>(s) - 0.5 * static_cast<double>(series.size() - 1)) : 0;
      if (std::isfinite(wl) && std::isfinite(wh)) draw_whisker(c, whisker(sx(x[i]) + dx, wl, wh, y, 3));
      c.raw("<g><title>" + xml_escape(series[s].label + " at " + sig(x[i]) + ": " + sig(series[s].y[i])) +
            "</title>");
      c.circle(sx(x[i]) + dx, y(v), 3.5, {"#ffffff", series_color(s), 1});
      c.raw("</g>");
    }
  }
  legend(c, series);
  return c.str();
}

}  // namespace foresight::experiments
