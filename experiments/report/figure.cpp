#include "experiments/report/figure.hpp"

#include <cairo-pdf.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace fs = std::filesystem;

namespace foresight::experiments {

namespace {

// A Canvas on a Cairo context whose user space is the figure's pixels.
class CairoCanvas : public Canvas {
 public:
  explicit CairoCanvas(cairo_t* cr) : cr_(cr) {}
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
  cairo_t* cr_;
};

// Draws on a surface whose device units are `scale` per figure pixel, white background.
void draw_on(cairo_surface_t* surface, double scale, FigureSize size, const DrawFn& draw) {
  cairo_t* cr = cairo_create(surface);
  cairo_scale(cr, scale, scale);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_rectangle(cr, 0, 0, size.width, size.height);
  cairo_fill(cr);
  CairoCanvas canvas(cr);
  draw(canvas, size);
  const cairo_status_t st = cairo_status(cr);
  cairo_destroy(cr);
  if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error(std::string("cairo: ") + cairo_status_to_string(st));
}

}  // namespace

FigureSize parse_size(const std::string& text, const std::string& where) {
  double w = 0, h = 0;
  char unit[8] = {0}, extra = 0;
  const int n = std::sscanf(text.c_str(), "%lfx%lf%7[a-z]%c", &w, &h, unit, &extra);
  const std::string u = n >= 3 ? unit : "px";
  double per = 0;  // CSS pixels per unit
  if (u == "px") per = 1;
  else if (u == "in") per = 96;
  else if (u == "cm") per = 96 / 2.54;
  else if (u == "mm") per = 96 / 25.4;
  else if (u == "pt") per = 96.0 / 72;
  if (n < 2 || n > 3 || per == 0 || !std::isfinite(w) || !std::isfinite(h) || w <= 0 || h <= 0)
    throw InputError(where, "expected WIDTHxHEIGHT with an optional unit px, in, cm, mm or pt (e.g. 640x400, "
                            "6.5x4in), got '" + text + "'");
  const FigureSize s{w * per, h * per};
  if (s.width < 16 || s.height < 16 || s.width > 20000 || s.height > 20000)
    throw InputError(where, "expected a size between 16 and 20000 pixels a side, got '" + text + "'");
  return s;
}

double parse_dpi(const std::string& text, const std::string& where) {
  double d = 0;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%lf%c", &d, &extra) != 1 || !std::isfinite(d) || d < 1 || d > 2400)
    throw InputError(where, "expected a resolution in dots per inch, 1 to 2400, got '" + text + "'");
  return d;
}

std::string figure_format(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  return ext == ".svg" || ext == ".pdf" || ext == ".png" ? ext : "";
}

std::string svg_drawing(FigureSize size, const DrawFn& draw) {
  SvgCanvas canvas(size.width, size.height);
  canvas.rect(0, 0, size.width, size.height, {"none", "#ffffff"});
  draw(canvas, size);
  return canvas.str();
}

void write_drawing(const std::string& path, FigureSize size, double dpi, const DrawFn& draw) {
  const std::string ext = figure_format(path);
  if (ext.empty()) throw InputError(path, "expected a file name ending in .pdf, .svg or .png");
  const std::string tmp = path + ".tmp";
  std::error_code ec;
  try {
    if (ext == ".svg") {
      std::ofstream out(tmp, std::ios::binary);
      out << svg_drawing(size, draw) << "\n";
      if (!out) throw InputError(tmp, "cannot write");
    } else if (ext == ".pdf") {
      const double pt = 72.0 / 96.0;
      cairo_surface_t* s = cairo_pdf_surface_create(tmp.c_str(), size.width * pt, size.height * pt);
      if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(s);
        throw InputError(tmp, "cannot write the PDF");
      }
      draw_on(s, pt, size, draw);
      cairo_surface_finish(s);
      const cairo_status_t st = cairo_surface_status(s);
      cairo_surface_destroy(s);
      if (st != CAIRO_STATUS_SUCCESS) throw InputError(tmp, "cannot write the PDF");
    } else {
      const double scale = dpi / 96.0;
      const int w = static_cast<int>(std::ceil(size.width * scale - 1e-9));
      const int h = static_cast<int>(std::ceil(size.height * scale - 1e-9));
      if (static_cast<double>(w) * h > 4e8) throw InputError(path, "the PNG would exceed 400 megapixels");
      cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
      draw_on(s, scale, size, draw);
      cairo_surface_flush(s);
      const cairo_status_t st = cairo_surface_write_to_png(s, tmp.c_str());
      cairo_surface_destroy(s);
      if (st != CAIRO_STATUS_SUCCESS) throw InputError(tmp, "cannot write the PNG");
    }
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(path, "cannot write: " + ec.message());
  }
}

}  // namespace foresight::experiments
