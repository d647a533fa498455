// Figure 1 (docs/report.md): one trial's paths on one map, drawn on a
// Canvas and written as SVG, PDF or PNG (experiments/report/figure.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/cleanup.hpp"
#include "core/error.hpp"
#include "core/input.hpp"
#include "experiments/report/report.hpp"

namespace foresight::experiments {

namespace {
constexpr double kMargin = 12, kLegend = 26, kTitle = 22, kLegendRow = 17;

double paper_cell(int w, int h) { return std::clamp(std::floor(720.0 / std::max(w, h)), 3.0, 16.0); }

std::pair<double, double> robot_at(const json& t) { return {t["r"][0].get<double>(), t["r"][1].get<double>()}; }

// The frames of an episode: every tick, then the state after the last move.
const json& frame(const json& e, size_t i) { return i < e["ticks"].size() ? e["ticks"][i] : e["last"]; }
size_t frames(const json& e) { return e["ticks"].size() + 1; }

double text_width(const std::string& s, double size) {
  size_t chars = 0;
  for (unsigned char ch : s) chars += (ch & 0xc0) != 0x80;
  return 0.56 * size * static_cast<double>(chars);
}

struct LegendItem {
  std::string label, color;
  double width = 3, opacity = 1;
  bool dot = false;
};

std::vector<LegendItem> legend_items(const std::vector<json>& episodes, const std::vector<std::string>& labels,
                                     const std::string& snapshots) {
  std::vector<LegendItem> items;
  for (size_t m = 0; m < episodes.size(); ++m) {
    const json& r = episodes[m]["result"];
    items.push_back({labels[m] + (r.value("success", false)
                                      ? " (" + std::to_string(static_cast<int>(std::lround(r.value("path_length", 0.0)))) + ")"
                                      : " (" + r.value("failure", std::string("failed")) + ")"),
                     series_color(m)});
  }
  items.push_back({"obstacle tracks", "#e0301e", 2, 0.5});
  if (!snapshots.empty()) items.push_back({snapshots, "#e0301e", 2, 1, true});
  return items;
}

int legend_rows(const std::vector<LegendItem>& items, double width) {
  int rows = 1;
  double x = 0;
  for (const auto& it : items) {
    const double w = 40 + text_width(it.label, 12);
    if (x > 0 && x + w > width) ++rows, x = 0;
    x += w;
  }
  return rows;
}
}  // namespace

void parse_ticks(const std::string& text, const std::string& where, FigureOptions& o) {
  int a = 0, b = -1, n = 0;
  char extra = 0;
  const bool open = !text.empty() && text.back() == ':';
  if (open) n = std::sscanf(text.c_str(), "%d:%c", &a, &extra) == 1 ? 1 : 0;
  else n = std::sscanf(text.c_str(), "%d:%d%c", &a, &b, &extra) == 2 ? 2 : 0;
  if (n == 0 || a < 0 || (!open && b < a))
    throw InputError(where, "expected ticks A:B with 0 <= A <= B (or A: for the rest), got '" + text + "'");
  o.from = a;
  o.to = open ? -1 : b;
}

FigureSize figure_size(int width, int height) {
  const double c = paper_cell(width, height);
  return {c * width + 2 * kMargin, c * height + 2 * kMargin + kLegend + kTitle};
}

void draw_figure(Canvas& cv, FigureSize size, const std::vector<json>& episodes, const std::vector<std::string>& labels,
                 const std::string& title, const FigureOptions& o) {
  if (episodes.empty()) return;
  const json& e0 = episodes[0];
  const int w = e0["width"].get<int>(), h = e0["height"].get<int>();
  // The window of frames shown, over the longest episode (every method sees the same obstacles).
  const json* longest = &episodes[0];
  for (const auto& e : episodes)
    if (e["ticks"].size() > (*longest)["ticks"].size()) longest = &e;
  const int last = static_cast<int>(frames(*longest)) - 1;
  const int from = std::min(o.from, last), to = o.to < 0 ? last : std::min(o.to, last);
  std::vector<int> snaps;
  const int k = std::max(0, o.snapshots);
  for (int i = 0; i < k; ++i)
    snaps.push_back(k == 1 ? to : from + static_cast<int>(std::lround(static_cast<double>(to - from) * i / (k - 1))));
  snaps.erase(std::unique(snaps.begin(), snaps.end()), snaps.end());
  std::string snap_label;
  if (!snaps.empty()) {
    snap_label = "at tick";
    for (size_t i = 0; i < snaps.size(); ++i) snap_label += (i ? ", " : " ") + std::to_string(snaps[i]);
    snap_label += " (fainter: earlier)";
  }
  const auto items = legend_items(episodes, labels, snap_label);
  const int rows = legend_rows(items, size.width - 2 * kMargin);
  const double legend_h = kLegend + kLegendRow * (rows - 1);
  const double c = std::max(0.5, std::min((size.width - 2 * kMargin) / w, (size.height - 2 * kMargin - legend_h - kTitle) / h));
  const double ox = kMargin + 0.5 * (size.width - 2 * kMargin - c * w), oy = kMargin + kTitle;
  auto X = [&](double x) { return ox + (x + 0.5) * c; };
  auto Y = [&](double y) { return oy + (y + 0.5) * c; };
  cv.text(kMargin, kMargin + 10, title + (from > 0 || to < last ? " · ticks " + std::to_string(from) + "–" + std::to_string(to) : ""),
          13, 's', "#111111");
  cv.rect(ox, oy, c * w, c * h, {"#888888", "#ffffff", 1});
  for (const auto& i : e0["static"]) {
    const int cell = i.get<int>();
    cv.rect(ox + (cell % w) * c, oy + (cell / w) * c, c, c, {"none", "#555555"});
  }
  // The obstacles' true tracks over the window.
  const size_t n = (*longest)["last"]["o"].size() / 2;
  for (size_t i = 0; i < n; ++i) {
    std::vector<std::pair<double, double>> pts;
    for (int f = from; f <= to; ++f) {
      const json& ob = frame(*longest, static_cast<size_t>(f))["o"];
      pts.push_back({X(ob[2 * i].get<double>()), Y(ob[2 * i + 1].get<double>())});
    }
    cv.polyline(pts, {"#e0301e", "none", std::max(1.0, c / 6), 0.3});
  }
  // Obstacles where they were at the chosen ticks, fading into the past.
  for (size_t s = 0; s < snaps.size(); ++s) {
    const double alpha = snaps.size() == 1 ? 1.0 : 0.2 + 0.8 * static_cast<double>(s) / static_cast<double>(snaps.size() - 1);
    const json& ob = frame(*longest, static_cast<size_t>(snaps[s]))["o"];
    for (size_t i = 0; i < n; ++i)
      cv.circle(X(ob[2 * i].get<double>()), Y(ob[2 * i + 1].get<double>()), std::max(1.8, 0.38 * c),
                {"none", "#e0301e", 1, alpha});
  }
  // Paths over the window, each method slightly offset so that shared cells show both.
  for (size_t m = 0; m < episodes.size(); ++m) {
    const json& e = episodes[m];
    const int end = std::min(to, static_cast<int>(frames(e)) - 1);
    const double off = (static_cast<double>(m) - 0.5 * static_cast<double>(episodes.size() - 1)) * std::max(1.0, c / 5);
    std::vector<std::pair<double, double>> pts;
    for (int f = std::min(from, end); f <= end; ++f) {
      const auto [x, y] = robot_at(frame(e, static_cast<size_t>(f)));
      pts.push_back({X(x) + off, Y(y) + off});
    }
    cv.polyline(pts, {series_color(m), "none", std::max(2.0, c / 3.5)});
    for (size_t s = 0; s < snaps.size(); ++s) {
      if (snaps[s] > end) continue;
      const double alpha = snaps.size() == 1 ? 1.0 : 0.2 + 0.8 * static_cast<double>(s) / static_cast<double>(snaps.size() - 1);
      const auto [x, y] = robot_at(frame(e, static_cast<size_t>(snaps[s])));
      cv.circle(X(x) + off, Y(y) + off, std::max(2.0, 0.32 * c), {"#ffffff", series_color(m), 1, alpha});
    }
    const bool failed_here = !e["result"].value("success", false) && end == static_cast<int>(frames(e)) - 1;
    if (failed_here) {
      const auto [lx, ly] = robot_at(e["last"]);
      const double r = std::max(4.0, c * 0.8);
      const Style st{"#dd0000", "none", std::max(2.0, c / 4)};
      cv.line(X(lx) - r, Y(ly) - r, X(lx) + r, Y(ly) + r, st);
      cv.line(X(lx) + r, Y(ly) - r, X(lx) - r, Y(ly) + r, st);
    }
  }
  const double sx = X(e0["start"][0].get<double>()), sy = Y(e0["start"][1].get<double>());
  const double gx = X(e0["goal"][0].get<double>()), gy = Y(e0["goal"][1].get<double>());
  const double mark = std::max(3.0, c * 0.6);
  cv.circle(sx, sy, mark, {"#000000", "#2ca02c", 1});
  cv.rect(gx - mark, gy - mark, 2 * mark, 2 * mark, {"#000000", "#ffd700", 1});
  // Legend, wrapped to the width.
  double lx = kMargin, ly = oy + c * h + 18;
  for (const auto& it : items) {
    const double iw = 40 + text_width(it.label, 12);
    if (lx > kMargin && lx + iw > size.width - kMargin) lx = kMargin, ly += kLegendRow;
    if (it.dot) cv.circle(lx + 9, ly - 4, 4, {"none", it.color, 1, it.opacity});
    else cv.line(lx, ly - 4, lx + 18, ly - 4, {it.color, "none", it.width, it.opacity});
    cv.text(lx + 22, ly, it.label, 12, 's');
    lx += iw;
  }
}

void write_figure(const std::string& path, const std::vector<json>& episodes, const std::vector<std::string>& labels,
                  const std::string& title, const FigureOptions& options) {
  if (episodes.empty()) throw InputError(path, "nothing to draw");
  FigureSize size = options.size;
  if (size.width <= 0 || size.height <= 0) {
    size = figure_size(episodes[0]["width"].get<int>(), episodes[0]["height"].get<int>());
    // Room for a wrapped legend.
    const auto items = legend_items(episodes, labels, options.snapshots > 0 ? "at tick 000, 000, 000, 000 (fainter: earlier)" : "");
    size.height += kLegendRow * (legend_rows(items, size.width - 2 * kMargin) - 1);
  }
  write_drawing(path, size, options.dpi,
                [&](Canvas& c, FigureSize s) { draw_figure(c, s, episodes, labels, title, options); });
}

}  // namespace foresight::experiments
