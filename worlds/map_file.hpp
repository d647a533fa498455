// Map files as foresight Grids: MovingAI `.map` and `.scen`, ROS map_server
// YAML + PGM/PNG (docs/maps.md).
//
// Coordinates (docs/architecture.md): cell (x, y), x the column, y the row counted
// DOWN from the top, (0, 0) top-left.
// - MovingAI (Sturtevant, "Benchmarks for Grid-Based Pathfinding", IEEE
//   TCIAIG 4(2), 2012; https://movingai.com/benchmarks/formats.html): the
//   file's row r is y = r, its column c is x = c, as the format defines.
//   Header `type octile`, `height H`, `width W` (either order), `map`, then H
//   rows of W characters: '.', 'G', 'S' passable; '@', 'O', 'T', 'W'
//   blocked. LF or CRLF line endings.
// - ROS map_server (http://wiki.ros.org/map_server, YAML format): the image
//   is read as it is seen, image row 0 (the TOP) is y = 0, so the grid looks
//   like the picture. ROS's own grid counts rows from the BOTTOM (its origin
//   is the pose of the lower-left pixel), so ROS cell (i, j) is foresight
//   cell (i, H-1-j); RosMap::world_of / cell_of_world convert to metres.
//   Occupancy as map_server computes it: the mean of the colour channels
//   (alpha excluded) c in 0..255, c = 255 - c when `negate`, p = (255 - c) /
//   255; p > occupied_thresh blocked, p < free_thresh free, in between
//   "uncertain" (map_server's unknown, or a scaled cost in mode `scale`),
//   blocked unless the reader is told otherwise. Mode `raw`: the pixel value
//   v is the occupancy in percent (p = v / 100), v > 100 is unknown.
//
// Every reader throws InputError for a malformed file, naming the file and
// the line ("FILE:LINE: ..." or, inside the YAML, "FILE:LINE:COL: ...").
#pragma once

#include <string>
#include <vector>

#include "core/grid.hpp"

namespace foresight::worlds {

/// Reads a MovingAI `.map` file. The grid's connectivity is left at `conn`.
Grid read_movingai_map(const std::string& file, Connectivity conn = Connectivity::eight);
/// The same from text in memory (`file` names it in errors).
Grid parse_movingai_map(const std::string& text, const std::string& file,
                        Connectivity conn = Connectivity::eight);

/// One query of a MovingAI scenario: `bucket map W H sx sy gx gy optimal`.
struct ScenarioQuery {
  int line = 0;  // 1-based line in the file
  int bucket = 0;
  std::string map;  // as written ("maps/dao/arena.map" or "arena.map")
  int width = 0, height = 0;
  Cell start, goal;
  double optimal = 0.0;
  double tolerance = 0.0;  // |cost - optimal| allowed, from the printed precision
};

/// A MovingAI `.scen` file: "version 1" (tab-separated) or the old "version
/// 1.0" (space-separated, two decimals); fields split on any white space.
///
/// Tolerance: when every length in the file is printed with the same number
/// d >= 1 of decimals (fixed format: "%.2f", "%.8f"), half a unit of the
/// last decimal, 0.5e-d; otherwise the lengths are "%g" (six significant
/// digits, trailing zeros dropped) and the tolerance is one unit of the
/// sixth significant digit: the 2011 files' lengths are up to one unit low
/// there (87.88225 is printed 87.8822, 294.7645 as 294.764), as if summed
/// in single precision. Both get 1e-9 relative slack for rounding.
struct Scenario {
  std::string version;  // "1", "1.0", or "" when the file has no version line
  std::vector<ScenarioQuery> queries;
};

Scenario read_scenario(const std::string& file);
Scenario parse_scenario(const std::string& text, const std::string& file);

/// Where the map of a scenario is: `scen_dir/map_field`, else
/// `scen_dir/basename(map_field)`, else the scenario's name without `.scen`
/// (arena.map.scen -> arena.map). Throws InputError naming the candidates.
std::string find_scenario_map(const std::string& scen_file, const std::string& map_field);

/// How cells between free_thresh and occupied_thresh are read.
enum class Uncertain { blocked, free };

/// A ROS map_server map: its YAML fields and the grid.
struct RosMap {
  Grid grid;
  std::string image;                                        // resolved path of the image
  double resolution = 0.05;                                 // metres per cell
  double origin_x = 0.0, origin_y = 0.0, origin_yaw = 0.0;  // pose of the lower-left pixel
  bool negate = false;
  double occupied_thresh = 0.65, free_thresh = 0.196;
  std::string mode = "trinary";  // trinary | scale | raw
  int uncertain_cells = 0;       // cells between the thresholds (or unknown in raw mode)

  /// World position (metres) of a continuous foresight position (cell centres integers).
  Vec2 world_of(const Vec2& p) const;
  /// The foresight cell containing a world position (metres); may be outside the grid.
  Cell cell_of_world(const Vec2& w) const;
};

/// Reads a map_server YAML file and its image (relative to the YAML's
/// directory). Keys: image, resolution, origin [x, y, yaw] (required);
/// negate (0), occupied_thresh (0.65), free_thresh (0.196), mode
/// (trinary) optional; any other key is an error.
RosMap read_ros_map(const std::string& yaml_file, Uncertain uncertain = Uncertain::blocked,
                    Connectivity conn = Connectivity::eight);

/// A grey image, row 0 at the top: value(x, y) = channel mean in 0..255.
struct GrayImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> value;  // row-major
};
/// Reads a PGM (P2 ascii or P5 binary, maxval up to 65535, scaled to 0..255)
/// or a PNG (any colour type, through libpng). Throws InputError.
GrayImage read_image(const std::string& file);

}  // namespace foresight::worlds
