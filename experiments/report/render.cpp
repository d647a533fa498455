// Figure 1 (docs/report.md): one trial's paths on one map, drawn on a
// Canvas; the SVG canvas of plot.hpp, or a Cairo canvas for PNG.
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "experiments/report/report.hpp"

namespace fs = std::filesystem;

namespace foresight::experiments {

namespace {
constexpr double kMargin = 12, kLegend = 26, kTitle = 22;

double cell_px(int w, int h) { return std::clamp(std::floor(720.0 / std::max(w, h)), 3.0, 16.0); }

// A Cairo canvas on an image surface (colours "#rrggbb").
class CairoCanvas : public Canvas {
 public:
  CairoCanvas(int w, int h)
      : surface_(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h)), cr_(cairo_create(surface_)) {
    cairo_set_source_rgb(cr_, 1, 1, 1);
    cairo_paint(cr_);
  }
  ~CairoCanvas() override {
    cairo_destroy(cr_);
    cairo_surface_destroy(surface_);
  }
  CairoCanvas(const CairoCanvas&) = delete;
  CairoCanvas& operator=(const CairoCanvas&) = delete;
  void rect(double x, double y, double w, double h, const Style& s) override {
    cairo_rectangle(cr_, x, y, w, h);
    paint(s);
  }
  void line(double x0, double y0, double x1, double y1, const Style& s) override {
    cairo_move_to(cr_, x0, y0);
    cairo_line_to(cr_, x1, y1);
    paint(s);
  }
  void polyline(const std::vector<std::pair<double, double>>& pts, const Style& s) override {
    if (pts.empty()) return;
    cairo_move_to(cr_, pts[0].first, pts[0].second);
    for (size_t i = 1; i < pts.size(); ++i) cairo_line_to(cr_, pts[i].first, pts[i].second);
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
    paint(s);
  }
  void circle(double cx, double cy, double r, const Style& s) override {
    cairo_new_sub_path(cr_);
    cairo_arc(cr_, cx, cy, r, 0, 2 * M_PI);
    paint(s);
  }
  void ellipse(double cx, double cy, double rx, double ry, double angle, const Style& s) override {
    cairo_save(cr_);
    cairo_translate(cr_, cx, cy);
    cairo_rotate(cr_, angle);
    cairo_scale(cr_, std::max(rx, 1e-6), std::max(ry, 1e-6));
    cairo_new_sub_path(cr_);
    cairo_arc(cr_, 0, 0, 1, 0, 2 * M_PI);
    cairo_restore(cr_);
    paint(s);
  }
  void text(double x, double y, const std::string& t, double size, char anchor, const std::string& color,
            bool vertical) override {
    cairo_save(cr_);
    cairo_select_font_face(cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_, size);
    cairo_text_extents_t ext;
    cairo_text_extents(cr_, t.c_str(), &ext);
    cairo_translate(cr_, x, y);
    if (vertical) cairo_rotate(cr_, -M_PI / 2);
    const double dx = anchor == 'm' ? -ext.x_advance / 2 : anchor == 'e' ? -ext.x_advance : 0;
    cairo_move_to(cr_, dx, 0);
    source(color, 1);
    cairo_show_text(cr_, t.c_str());
    cairo_restore(cr_);
  }
  void write_png(const std::string& path) {
    cairo_surface_flush(surface_);
    if (cairo_surface_write_to_png(surface_, path.c_str()) != CAIRO_STATUS_SUCCESS)
      throw InputError(path, "cannot write the PNG");
  }

 private:
  void source(const std::string& c, double opacity) {
    unsigned r = 0, g = 0, b = 0;
    if (c.size() == 7) std::sscanf(c.c_str(), "#%02x%02x%02x", &r, &g, &b);
    cairo_set_source_rgba(cr_, r / 255.0, g / 255.0, b / 255.0, opacity);
  }
  void paint(const Style& s) {
    if (s.fill != "none") {
      source(s.fill, s.opacity);
      if (s.stroke != "none") cairo_fill_preserve(cr_);
      else cairo_fill(cr_);
    }
    if (s.stroke != "none") {
      source(s.stroke, s.opacity);
      cairo_set_line_width(cr_, s.width);
      const double dash[] = {4, 3};
      cairo_set_dash(cr_, dash, s.dashed ? 2 : 0, 0);
      cairo_stroke(cr_);
    }
    cairo_new_path(cr_);
  }
  cairo_surface_t* surface_;
  cairo_t* cr_;
};

std::pair<double, double> robot_at(const json& t) { return {t["r"][0].get<double>(), t["r"][1].get<double>()}; }
}  // namespace

std::pair<double, double> figure_size(int width, int height) {
  const double c = cell_px(width, height);
  return {c * width + 2 * kMargin, c * height + 2 * kMargin + kLegend + kTitle};
}

void draw_figure(Canvas& cv, const std::vector<json>& episodes, const std::vector<std::string>& labels,
                 const std::string& title) {
  if (episodes.empty()) return;
  const json& e0 = episodes[0];
  const int w = e0["width"].get<int>(), h = e0["height"].get<int>();
  const double c = cell_px(w, h), ox = kMargin, oy = kMargin + kTitle;
  auto X = [&](double x) { return ox + (x + 0.5) * c; };
  auto Y = [&](double y) { return oy + (y + 0.5) * c; };
  cv.text(ox, kMargin + 10, title, 13, 's', "#111111");
  cv.rect(ox, oy, c * w, c * h, {"#888888", "#ffffff", 1});
  for (const auto& i : e0["static"]) {
    const int k = i.get<int>();
    cv.rect(ox + (k % w) * c, oy + (k / w) * c, c, c, {"none", "#555555"});
  }
  // The obstacles' true tracks, from the longest episode (every method sees the same motion).
  const json* longest = &episodes[0];
  for (const auto& e : episodes)
    if (e["ticks"].size() > (*longest)["ticks"].size()) longest = &e;
  const size_t n = (*longest)["last"]["o"].size() / 2;
  for (size_t i = 0; i < n; ++i) {
    std::vector<std::pair<double, double>> pts;
    for (const auto& t : (*longest)["ticks"]) pts.push_back({X(t["o"][2 * i].get<double>()), Y(t["o"][2 * i + 1].get<double>())});
    const json& l = (*longest)["last"]["o"];
    pts.push_back({X(l[2 * i].get<double>()), Y(l[2 * i + 1].get<double>())});
    cv.polyline(pts, {"#e0301e", "none", std::max(1.0, c / 6), 0.35});
    cv.circle(pts.front().first, pts.front().second, std::max(1.5, c / 4), {"none", "#e0301e", 1, 0.6});
  }
  // Paths.
  for (size_t m = 0; m < episodes.size(); ++m) {
    const json& e = episodes[m];
    std::vector<std::pair<double, double>> pts;
    for (const auto& t : e["ticks"]) {
      const auto [x, y] = robot_at(t);
      pts.push_back({X(x), Y(y)});
    }
    const auto [lx, ly] = robot_at(e["last"]);
    pts.push_back({X(lx), Y(ly)});
    const double off = (static_cast<double>(m) - 0.5 * static_cast<double>(episodes.size() - 1)) * std::max(1.0, c / 5);
    for (auto& p : pts) p = {p.first + off, p.second + off};
    cv.polyline(pts, {series_color(m), "none", std::max(2.0, c / 3.5)});
    if (!e["result"].value("success", false)) {
      const double r = std::max(4.0, c * 0.8);
      const Style s{"#dd0000", "none", std::max(2.0, c / 4)};
      cv.line(X(lx) - r, Y(ly) - r, X(lx) + r, Y(ly) + r, s);
      cv.line(X(lx) + r, Y(ly) - r, X(lx) - r, Y(ly) + r, s);
    }
  }
  const double sx = X(e0["start"][0].get<double>()), sy = Y(e0["start"][1].get<double>());
  const double gx = X(e0["goal"][0].get<double>()), gy = Y(e0["goal"][1].get<double>());
  cv.circle(sx, sy, std::max(3.0, c * 0.6), {"#000000", "#2ca02c", 1});
  cv.rect(gx - std::max(3.0, c * 0.6), gy - std::max(3.0, c * 0.6), 2 * std::max(3.0, c * 0.6),
          2 * std::max(3.0, c * 0.6), {"#000000", "#ffd700", 1});
  // Legend.
  double lx = ox;
  const double ly = oy + c * h + 18;
  for (size_t m = 0; m < episodes.size(); ++m) {
    const json& r = episodes[m]["result"];
    const std::string label = labels[m] + (r.value("success", false)
                                                ? " (" + std::to_string(static_cast<int>(std::lround(r.value("path_length", 0.0)))) + ")"
                                                : " (" + r.value("failure", std::string("failed")) + ")");
    cv.line(lx, ly - 4, lx + 18, ly - 4, {series_color(m), "none", 3});
    cv.text(lx + 22, ly, label, 12, 's');
    lx += 40 + 7.0 * static_cast<double>(label.size());
  }
  cv.line(lx, ly - 4, lx + 18, ly - 4, {"#e0301e", "none", 2, 0.5});
  cv.text(lx + 22, ly, "obstacle tracks", 12, 's');
}

void write_figure(const std::string& path, const std::vector<json>& episodes, const std::vector<std::string>& labels,
                  const std::string& title) {
  if (episodes.empty()) throw InputError(path, "nothing to draw");
  const auto [w, h] = figure_size(episodes[0]["width"].get<int>(), episodes[0]["height"].get<int>());
  const fs::path p = path, tmp = path + ".tmp";
  const std::string ext = p.extension().string();
  if (ext == ".svg") {
    SvgCanvas cv(w, h);
    cv.rect(0, 0, w, h, {"none", "#ffffff"});
    draw_figure(cv, episodes, labels, title);
    std::ofstream out(tmp, std::ios::binary);
    out << cv.str() << "\n";
    if (!out) throw InputError(tmp.string(), "cannot write");
  } else if (ext == ".png") {
    CairoCanvas cv(static_cast<int>(std::ceil(w)), static_cast<int>(std::ceil(h)));
    draw_figure(cv, episodes, labels, title);
    cv.write_png(tmp.string());
  } else {
    throw InputError(path, "expected a file name ending in .svg or .png");
  }
  fs::rename(tmp, p);
}

}  // namespace foresight::experiments
