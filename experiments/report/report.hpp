// `foresight report DIR`: one self-contained HTML page from a results
// directory (docs/report.md): DIR/summary.md's tables, the paired
// comparisons of summary.json with significance marks, bar charts with 95 %
// interval whiskers, metrics against each swept parameter, the tracking
// study's charts, and the episode viewer over the recorded episodes of
// DIR/results.db (inlined, no network: a file:// page cannot fetch files).
//
// `foresight render`: the paper's Figure 1 from one trial's episodes (the
// chosen methods' paths on one map, static obstacles, the obstacles' tracks)
// drawn on a Canvas: SVG, or PNG through Cairo.
#pragma once

#include <string>
#include <vector>

#include "core/params.hpp"
#include "experiments/report/plot.hpp"
#include "experiments/report/figure.hpp"

namespace foresight::experiments {

struct ReportOptions {
  size_t episode_budget_bytes = 3'500'000;  // inlined episodes beyond this are left out
};

struct ReportInfo {
  size_t bytes = 0;
  int episodes_inlined = 0, episodes_left_out = 0;
};

/// The report's HTML for results directory `dir` (summary.json must exist;
/// results.db is read when present). Throws InputError.
std::string make_report(const std::string& dir, const ReportOptions& options, ReportInfo* info = nullptr);

/// The episode as the viewer draws it: each estimate's covariance replaced by
/// its 95 % ellipse [x, y, a, b, angle in degrees] (covariance_ellipse).
json viewer_episode(const json& episode);

/// How Figure 1 is drawn: its size (0 x 0: the paper's layout, cells of
/// 3 to 16 pixels for the map's larger side to span about 720), the PNG
/// resolution, and the window of ticks shown: the robots' paths and the
/// obstacles' tracks from tick `from` to `to` (-1: the last), with every
/// obstacle and robot drawn where it was at `snapshots` ticks evenly spread
/// over the window, fainter the earlier.
struct FigureOptions {
  FigureSize size{0, 0};
  double dpi = 96;
  int from = 0, to = -1;
  int snapshots = 4;
};

/// Parses "A:B" (ticks, 0 <= A <= B; B may be empty for the last) into
/// options.from and options.to. Throws InputError naming `where`.
void parse_ticks(const std::string& text, const std::string& where, FigureOptions& options);

/// One trial's Figure 1 on `canvas` of `size`: `episodes[i]` is method
/// `labels[i]`'s episode of the same trial (same map and obstacles).
void draw_figure(Canvas& canvas, FigureSize size, const std::vector<json>& episodes,
                 const std::vector<std::string>& labels, const std::string& title, const FigureOptions& options);
/// The paper's layout: the size in pixels for a width x height grid.
FigureSize figure_size(int width, int height);

/// Writes the figure to `path`: .svg, .pdf or .png (experiments/report/figure.hpp);
/// to a temporary file renamed into place. Throws InputError.
void write_figure(const std::string& path, const std::vector<json>& episodes,
                  const std::vector<std::string>& labels, const std::string& title,
                  const FigureOptions& options = {});

}  // namespace foresight::experiments
