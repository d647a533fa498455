// Figure files at a requested size and resolution (docs/report.md,
// "Figures"): a drawing on a Canvas (experiments/plot.hpp) written as SVG
// (the SvgCanvas: text stays text), PDF (Cairo's PDF surface: vector, fonts
// embedded, one page of the figure's size) or PNG (Cairo's image surface).
//
// Sizes are in CSS pixels (1/96 inch) unless a unit is given: "640x400",
// "6.5x4in", "16x10cm", "160x100mm", "468x288pt". A figure is drawn in its
// own pixel coordinates, then scaled: to points for PDF (x 72/96), to
// `dpi` / 96 device pixels for PNG (96 dpi: one pixel per unit; 300 dpi
// for print), and kept for SVG (width and height in px, a viewBox).
#pragma once

#include <functional>
#include <string>

#include "experiments/report/plot.hpp"

namespace foresight::experiments {

struct FigureSize {
  double width = 0, height = 0;  // CSS pixels
};

/// Parses "WxH" with an optional unit (px, in, cm, mm, pt); `where` names the
/// option in the InputError thrown on bad input (non-positive, above 20000 px).
FigureSize parse_size(const std::string& text, const std::string& where);

/// Parses a resolution in dots per inch (1..2400). Throws InputError.
double parse_dpi(const std::string& text, const std::string& where);

/// Draws on `canvas` whose size is `size` (pixels, y down).
using DrawFn = std::function<void(Canvas& canvas, FigureSize size)>;

/// The file formats by extension: ".svg", ".pdf", ".png"; "" otherwise.
std::string figure_format(const std::string& path);

/// Writes the drawing to `path` (its extension picks the format) through a
/// temporary file renamed at the end. Throws InputError.
void write_drawing(const std::string& path, FigureSize size, double dpi, const DrawFn& draw);

/// The drawing as SVG text (for pages that inline their figures).
std::string svg_drawing(FigureSize size, const DrawFn& draw);

}  // namespace foresight::experiments
