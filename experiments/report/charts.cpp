#include "experiments/report/charts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "experiments/analysis/format.hpp"

namespace foresight::experiments {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Style kAxisStyle{"#444444", "none", 1};
const Style kGridStyle{"#e2e2e2", "none", 1};

double text_width(const std::string& s, double size) {
  size_t chars = 0;  // UTF-8 code points
  for (unsigned char ch : s) chars += (ch & 0xc0) != 0x80;
  return 0.56 * size * static_cast<double>(chars);
}

// A value axis: data -> axis space (log10 when log), ticks in axis space with labels.
struct ValueAxis {
  bool log = false;
  double lo = 0, hi = 1;
  std::vector<double> ticks;
  std::vector<std::string> labels;
  double tr(double v) const {
    if (!std::isfinite(v)) return kNaN;
    if (!log) return v;
    return v > 0 ? std::log10(v) : kNaN;
  }
};

ValueAxis value_axis(const std::vector<double>& values, bool log, bool time_ms, bool zero = true) {
  ValueAxis a;
  a.log = log;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values) {
    const double t = a.tr(v);
    if (!std::isfinite(t)) continue;
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  if (!std::isfinite(lo)) lo = log ? 0 : 0, hi = 1;
  if (log) {
    a.lo = std::floor(lo + 1e-9);
    a.hi = std::max(a.lo + 1, std::ceil(hi - 1e-9));
    const int step = std::max(1, static_cast<int>(std::ceil((a.hi - a.lo) / 7)));
    for (double t = a.lo; t <= a.hi + 1e-9; t += step) {
      a.ticks.push_back(t);
      if (a.hi - a.lo < 3 && t < a.hi - 1e-9)
        for (double m : {2.0, 5.0}) a.ticks.push_back(t + std::log10(m));
    }
    std::sort(a.ticks.begin(), a.ticks.end());
    for (double t : a.ticks) {
      const double v = std::pow(10.0, t);
      a.labels.push_back(time_ms ? duration_ms(v, 2) : sig(v, 2));
    }
    return a;
  }
  if (zero && lo > 0 && lo < 0.5 * hi) lo = 0;
  if (zero && hi < 0 && hi > 0.5 * lo) hi = 0;
  const Axis n = nice_axis(lo, hi);
  a.lo = n.lo;
  a.hi = n.hi;
  a.ticks = n.ticks;
  for (double t : a.ticks) a.labels.push_back(time_ms ? (t == 0 ? "0" : duration_ms(t, 3)) : tick_label(t, n.step));
  return a;
}

std::vector<double> all_values(const std::vector<Series>& series) {
  std::vector<double> v;
  for (const auto& s : series) {
    v.insert(v.end(), s.y.begin(), s.y.end());
    v.insert(v.end(), s.lo.begin(), s.lo.end());
    v.insert(v.end(), s.hi.begin(), s.hi.end());
  }
  return v;
}

struct Legend {
  std::vector<std::pair<std::string, std::string>> items;  // label, colour
  bool boxes = false;                                      // squares instead of line marks
};

// Rows a legend needs within `width`.
int legend_rows(const Legend& l, double width) {
  if (l.items.empty()) return 0;
  int rows = 1;
  double x = 0;
  for (const auto& [label, color] : l.items) {
    const double w = 24 + text_width(label, 11) + 12;
    if (x > 0 && x + w > width) ++rows, x = 0;
    x += w;
  }
  return rows;
}

void draw_legend(Canvas& c, const Legend& l, double x0, double y, double width) {
  double x = x0;
  for (const auto& [label, color] : l.items) {
    const double w = 24 + text_width(label, 11) + 12;
    if (x > x0 && x + w > x0 + width) x = x0, y += 15;
    if (l.boxes) c.rect(x, y - 9, 10, 10, {"none", color});
    else {
      c.line(x, y - 4, x + 16, y - 4, {color, "none", 2.5});
      c.circle(x + 8, y - 4, 3, {"#ffffff", color, 1});
    }
    c.text(x + 20, y, label, 11, 's');
    x += w;
  }
}

// The plot area of a chart with a legend: frame, titles, y ticks and grid; returns the area.
struct Area {
  double x0, x1, y0, y1;
};

Area layout(Canvas& c, FigureSize size, const ChartText& text, const ValueAxis& ay, const Legend& legend,
            Scale& y) {
  const double W = size.width, H = size.height;
  double label_w = 0;
  for (const auto& l : ay.labels) label_w = std::max(label_w, text_width(l, 11));
  const double left = 26 + label_w + 6, right = 14, top = text.title.empty() ? 12 : 30;
  const int rows = legend_rows(legend, W - left - right);
  const double bottom = 42 + 15.0 * rows;
  Area a{left, W - right, top, H - bottom};
  y = Scale{ay.lo, ay.hi, a.y1, a.y0};
  for (size_t i = 0; i < ay.ticks.size(); ++i) {
    c.line(a.x0, y(ay.ticks[i]), a.x1, y(ay.ticks[i]), kGridStyle);
    c.text(a.x0 - 5, y(ay.ticks[i]) + 4, ay.labels[i], 11, 'e');
  }
  c.line(a.x0, a.y0, a.x0, a.y1, kAxisStyle);
  c.line(a.x0, a.y1, a.x1, a.y1, kAxisStyle);
  if (!text.title.empty()) c.text(W / 2, 18, text.title, 13, 'm', "#111111");
  c.text(14, (a.y0 + a.y1) / 2, text.ylabel + (ay.log ? " (log scale)" : ""), 11, 'm', "#222222", true);
  c.text((a.x0 + a.x1) / 2, a.y1 + 32, text.xlabel, 11, 'm');
  draw_legend(c, legend, a.x0, a.y1 + 48, a.x1 - a.x0);
  return a;
}

Legend series_legend(const std::vector<std::string>& labels) {
  Legend l;
  for (size_t i = 0; i < labels.size(); ++i) l.items.push_back({labels[i], series_color(i)});
  return l;
}

std::vector<std::string> labels_of(const std::vector<Series>& s) {
  std::vector<std::string> out;
  for (const auto& x : s) out.push_back(x.label);
  return out;
}
std::vector<std::string> labels_of(const std::vector<Sample>& s) {
  std::vector<std::string> out;
  for (const auto& x : s) out.push_back(x.label);
  return out;
}

void category_labels(Canvas& c, const Area& a, const std::vector<std::string>& categories) {
  const double group = (a.x1 - a.x0) / std::max<double>(1, static_cast<double>(categories.size()));
  for (size_t k = 0; k < categories.size(); ++k) {
    std::string label = categories[k];
    const size_t max_chars = static_cast<size_t>(std::max(4.0, group / 6.0));
    if (label.size() > max_chars) label = label.substr(0, max_chars - 1) + "…";
    c.line(a.x0 + group * (static_cast<double>(k) + 0.5), a.y1, a.x0 + group * (static_cast<double>(k) + 0.5),
           a.y1 + 4, kAxisStyle);
    c.text(a.x0 + group * (static_cast<double>(k) + 0.5), a.y1 + 16, label, 10, 'm');
  }
}

void colored_whisker(Canvas& c, double x, double lo, double hi, const Scale& y, const ValueAxis& ay,
                     const std::string& color) {
  const double l = ay.tr(lo), h = ay.tr(hi);
  if (!std::isfinite(l) || !std::isfinite(h)) return;
  const Whisker w = whisker(x, l, h, y, 3);
  const Style s{color, "none", 1.4};
  c.line(w.x, w.y_lo, w.x, w.y_hi, s);
  c.line(w.x - w.cap, w.y_lo, w.x + w.cap, w.y_lo, s);
  c.line(w.x - w.cap, w.y_hi, w.x + w.cap, w.y_hi, s);
}

double at(const std::vector<double>& v, size_t i) { return i < v.size() ? v[i] : kNaN; }

}  // namespace

bool wants_log(const std::vector<double>& values, LogScale mode) {
  if (mode != LogScale::Auto) return mode == LogScale::Always;
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (double v : values)
    if (std::isfinite(v) && v > 0) lo = std::min(lo, v), hi = std::max(hi, v);
  return hi > 0 && hi / lo > 100;
}

void dot_chart(Canvas& c, FigureSize size, const ChartText& text, const std::vector<std::string>& categories,
               const std::vector<Series>& series, LogScale log) {
  const auto values = all_values(series);
  const ValueAxis ay = value_axis(values, wants_log(values, log), text.time_ms);
  Scale y;
  const Area a = layout(c, size, text, ay, series_legend(labels_of(series)), y);
  category_labels(c, a, categories);
  const double group = (a.x1 - a.x0) / std::max<double>(1, static_cast<double>(categories.size()));
  const double spread = std::min(0.6 * group, 9.0 * static_cast<double>(series.size()));
  for (size_t k = 0; k < categories.size(); ++k)
    for (size_t s = 0; s < series.size(); ++s) {
      const double off = series.size() > 1 ? spread * (static_cast<double>(s) / static_cast<double>(series.size() - 1) - 0.5) : 0;
      const double x = a.x0 + group * (static_cast<double>(k) + 0.5) + off;
      const double v = ay.tr(at(series[s].y, k));
      if (!std::isfinite(v)) continue;
      colored_whisker(c, x, at(series[s].lo, k), at(series[s].hi, k), y, ay, series_color(s));
      c.circle(x, y(v), 3.5, {"#ffffff", series_color(s), 1});
    }
}

void line_chart(Canvas& c, FigureSize size, const ChartText& text, const std::vector<double>& x,
                const std::vector<Series>& series, const LineChartOptions& o) {
  auto values = all_values(series);
  const bool band = o.band.first < o.band.second;
  if (band) values.push_back(o.band.first), values.push_back(o.band.second);
  const ValueAxis ay = value_axis(values, wants_log(values, o.log_y), text.time_ms);
  const bool categorical = !o.xlabels.empty();
  ValueAxis ax = value_axis(x, !categorical && wants_log(x, o.log_x), false, false);
  if (categorical) {
    ax = ValueAxis{};
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (double v : x) lo = std::min(lo, v), hi = std::max(hi, v);
    ax.lo = lo - 0.5;
    ax.hi = hi + 0.5;
  }
  Scale y;
  const Area a = layout(c, size, text, ay, series_legend(labels_of(series)), y);
  const Scale sx{ax.lo, ax.hi, a.x0 + 8, a.x1 - 8};
  if (band) {
    const double top = y(ay.tr(o.band.second)), bottom = y(ay.tr(o.band.first));
    c.rect(a.x0 + 1, top, a.x1 - a.x0 - 1, bottom - top, {"none", "#8fd18f", 1, 0.35});
  }
  for (size_t i = 0; i < ax.ticks.size(); ++i) {
    c.line(sx(ax.ticks[i]), a.y1, sx(ax.ticks[i]), a.y1 + 4, kAxisStyle);
    c.text(sx(ax.ticks[i]), a.y1 + 16, ax.labels[i], 11, 'm');
  }
  for (size_t i = 0; i < o.xlabels.size() && i < x.size(); ++i) c.text(sx(x[i]), a.y1 + 16, o.xlabels[i], 10, 'm');
  for (size_t s = 0; s < series.size(); ++s) {
    const std::string& color = series_color(s);
    // Small horizontal offsets keep coincident whiskers apart.
    const double dx = series.size() > 1 ? 3.0 * (static_cast<double>(s) - 0.5 * static_cast<double>(series.size() - 1)) : 0;
    std::vector<std::pair<double, double>> pts;
    for (size_t i = 0; i < x.size(); ++i) {
      const double xv = ax.tr(x[i]), v = ay.tr(at(series[s].y, i));
      if (!std::isfinite(xv) || !std::isfinite(v)) continue;
      if (o.steps && !pts.empty()) pts.push_back({sx(xv) + dx, pts.back().second});
      pts.push_back({sx(xv) + dx, y(v)});
    }
    if (!categorical) c.polyline(pts, {color, "none", 2});
    if (!o.markers) continue;
    for (size_t i = 0; i < x.size(); ++i) {
      const double xv = ax.tr(x[i]), v = ay.tr(at(series[s].y, i));
      if (!std::isfinite(xv) || !std::isfinite(v)) continue;
      const double dxx = categorical ? 2 * dx : dx;
      colored_whisker(c, sx(xv) + dxx, at(series[s].lo, i), at(series[s].hi, i), y, ay, color);
      c.circle(sx(xv) + dxx, y(v), 3.2, {"#ffffff", color, 1});
    }
  }
}

double quantile_sorted(const std::vector<double>& v, double p) {
  if (v.empty()) return kNaN;
  const double h = (static_cast<double>(v.size()) - 1) * p;
  const size_t i = static_cast<size_t>(std::floor(h));
  if (i + 1 >= v.size()) return v.back();
  return v[i] + (h - static_cast<double>(i)) * (v[i + 1] - v[i]);
}

BoxStats box_stats(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  BoxStats b;
  b.n = v.size();
  if (v.empty()) {
    b.q1 = b.median = b.q3 = b.lo = b.hi = kNaN;
    return b;
  }
  std::sort(v.begin(), v.end());
  b.q1 = quantile_sorted(v, 0.25);
  b.median = quantile_sorted(v, 0.5);
  b.q3 = quantile_sorted(v, 0.75);
  const double f = 1.5 * (b.q3 - b.q1), lo_fence = b.q1 - f, hi_fence = b.q3 + f;
  b.lo = b.q1;
  b.hi = b.q3;
  for (double x : v) {
    if (x < lo_fence || x > hi_fence) b.outliers.push_back(x);
    else b.lo = std::min(b.lo, x), b.hi = std::max(b.hi, x);
  }
  return b;
}

void box_chart(Canvas& c, FigureSize size, const ChartText& text, const std::vector<std::string>& categories,
               const std::vector<Sample>& samples, LogScale log) {
  std::vector<double> values;
  for (const auto& s : samples)
    for (const auto& v : s.values) values.insert(values.end(), v.begin(), v.end());
  const ValueAxis ay = value_axis(values, wants_log(values, log), text.time_ms);
  Scale y;
  Legend legend = series_legend(labels_of(samples));
  legend.boxes = true;
  const Area a = layout(c, size, text, ay, legend, y);
  category_labels(c, a, categories);
  const double group = (a.x1 - a.x0) / std::max<double>(1, static_cast<double>(categories.size()));
  const double box = std::min(28.0, 0.8 * group / std::max<double>(1, static_cast<double>(samples.size())));
  for (size_t k = 0; k < categories.size(); ++k)
    for (size_t s = 0; s < samples.size(); ++s) {
      if (k >= samples[s].values.size()) continue;
      const BoxStats b = box_stats(samples[s].values[k]);
      if (b.n == 0) continue;
      const double x = a.x0 + group * static_cast<double>(k) + 0.5 * (group - box * static_cast<double>(samples.size())) +
                       box * (static_cast<double>(s) + 0.5);
      const std::string& color = series_color(s);
      auto Y = [&](double v) {
        const double t = ay.tr(v);
        return std::isfinite(t) ? y(std::clamp(t, ay.lo, ay.hi)) : a.y1;
      };
      const Style line{color, "none", 1.3};
      c.line(x, Y(b.lo), x, Y(b.q1), line);
      c.line(x, Y(b.q3), x, Y(b.hi), line);
      c.line(x - box / 4, Y(b.lo), x + box / 4, Y(b.lo), line);
      c.line(x - box / 4, Y(b.hi), x + box / 4, Y(b.hi), line);
      c.rect(x - 0.4 * box, Y(b.q3), 0.8 * box, std::max(0.8, Y(b.q1) - Y(b.q3)), {color, color, 1.3, 0.35});
      c.line(x - 0.4 * box, Y(b.median), x + 0.4 * box, Y(b.median), {"#111111", "none", 2});
      // At most 40 outliers per box, spread evenly over the sorted ones.
      std::vector<double> out = b.outliers;
      std::sort(out.begin(), out.end());
      const size_t step = std::max<size_t>(1, out.size() / 40);
      for (size_t i = 0; i < out.size(); i += step) c.circle(x, Y(out[i]), 1.6, {color, "none", 0.8, 0.7});
    }
}

void ecdf_chart(Canvas& c, FigureSize size, const ChartText& text, const std::vector<Sample>& samples, LogScale log) {
  std::vector<double> values;
  for (const auto& s : samples)
    if (!s.values.empty()) values.insert(values.end(), s.values[0].begin(), s.values[0].end());
  // The x axis holds the values (a time axis when text.time_ms); y is the fraction in [0, 1].
  const ValueAxis ax = value_axis(values, wants_log(values, log), text.time_ms, false);
  ValueAxis ay = value_axis({0.0, 1.0}, false, false);
  for (auto& l : ay.labels) l = sig(std::stod(l) * 100, 3) + " %";
  Scale y;
  const Area a = layout(c, size, text, ay, series_legend(labels_of(samples)), y);
  const Scale sx{ax.lo, ax.hi, a.x0, a.x1};
  for (size_t i = 0; i < ax.ticks.size(); ++i) {
    c.line(sx(ax.ticks[i]), a.y1, sx(ax.ticks[i]), a.y1 + 4, kAxisStyle);
    c.text(sx(ax.ticks[i]), a.y1 + 16, ax.labels[i], 11, 'm');
  }
  for (size_t s = 0; s < samples.size(); ++s) {
    if (samples[s].values.empty()) continue;
    std::vector<double> v;
    for (double x : samples[s].values[0])
      if (std::isfinite(ax.tr(x))) v.push_back(x);
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    // At most ~600 vertices: the steps at evenly spaced ranks (and the last).
    const size_t stride = std::max<size_t>(1, v.size() / 600);
    std::vector<std::pair<double, double>> pts{{sx(ax.tr(v[0])), y(0)}};
    const double n = static_cast<double>(v.size());
    for (size_t i = 0; i < v.size(); i += stride) {
      size_t j = i;  // the last of equal values
      while (j + 1 < v.size() && v[j + 1] == v[i]) ++j;
      const double xx = sx(ax.tr(v[i]));
      pts.push_back({xx, pts.back().second});
      pts.push_back({xx, y(static_cast<double>(j + 1) / n)});
      if (j > i) i = j - (j % stride);
    }
    pts.push_back({sx(ax.tr(v.back())), y(1)});
    pts.push_back({a.x1, y(1)});
    c.polyline(pts, {series_color(s), "none", 1.8});
  }
}

void stacked_bars(Canvas& c, FigureSize size, const ChartText& text, const std::vector<std::string>& categories,
                  const std::vector<Stack>& stacks) {
  std::vector<double> totals(categories.size(), 0);
  for (const auto& s : stacks)
    for (size_t k = 0; k < categories.size(); ++k)
      if (std::isfinite(at(s.values, k))) totals[k] += at(s.values, k);
  std::vector<double> range = totals;
  range.push_back(0);
  const ValueAxis ay = value_axis(range, false, false);
  Scale y;
  Legend legend;
  legend.boxes = true;
  for (const auto& s : stacks) legend.items.push_back({s.label, s.color});
  const Area a = layout(c, size, text, ay, legend, y);
  category_labels(c, a, categories);
  const double group = (a.x1 - a.x0) / std::max<double>(1, static_cast<double>(categories.size()));
  const double bar = std::min(56.0, 0.6 * group);
  for (size_t k = 0; k < categories.size(); ++k) {
    double base = 0;
    const double x = a.x0 + group * (static_cast<double>(k) + 0.5) - bar / 2;
    for (const auto& s : stacks) {
      const double v = at(s.values, k);
      if (!std::isfinite(v) || v <= 0) continue;
      c.rect(x, y(base + v), bar, y(base) - y(base + v), {"#ffffff", s.color, 0.6});
      base += v;
    }
  }
}

}  // namespace foresight::experiments
