#include "worlds/map_file.hpp"

#include <png.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>

#include "core/error.hpp"
#include "core/input.hpp"
#include "core/params.hpp"

namespace fs = std::filesystem;

namespace foresight::worlds {

namespace {

constexpr int kMaxSide = 65536;

// A regular file of at most kMaxMapFileBytes (core/input.hpp): a FIFO,
// device or directory is refused before reading, a sparse 4 GB file too.
std::string read_bytes(const std::string& file) { return read_input_file(file, kMaxMapFileBytes); }

std::string at_line(const std::string& file, int line) { return file + ":" + std::to_string(line); }
std::string at_col(const std::string& file, int line, int col) {
  return at_line(file, line) + ":" + std::to_string(col);
}

// Lines of a text, without their "\n" or "\r\n".
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {}
  bool next(std::string_view& out) {
    if (pos_ >= text_.size()) return false;
    size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    out = text_.substr(pos_, end - pos_);
    if (!out.empty() && out.back() == '\r') out.remove_suffix(1);
    pos_ = end + 1;
    ++line_;
    return true;
  }
  int line() const { return line_; }  // of the last line returned

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_ = 0;
};

std::vector<std::string_view> fields(std::string_view s) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

bool parse_int(std::string_view s, int& out) {
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && p == end;
}

std::string shown(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u >= 0x20 && u < 0x7f) return std::string("'") + c + "'";
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02x", u);
  return buf;
}

// 0 passable, 1 blocked, 2 unknown character.
std::array<std::uint8_t, 256> movingai_table() {
  std::array<std::uint8_t, 256> t{};
  t.fill(2);
  for (char c : {'.', 'G', 'S'}) t[static_cast<unsigned char>(c)] = 0;
  for (char c : {'@', 'O', 'T', 'W'}) t[static_cast<unsigned char>(c)] = 1;
  return t;
}

}  // namespace

// ---------------------------------------------------------------- MovingAI map

Grid parse_movingai_map(const std::string& text, const std::string& file, Connectivity conn) {
  Lines lines(text);
  std::string_view l;
  int width = -1, height = -1;
  bool type = false;
  for (;;) {
    if (!lines.next(l))
      throw InputError(at_line(file, lines.line() + 1),
                       "truncated header: expected 'type octile', 'height H', 'width W', 'map'");
    const auto f = fields(l);
    const int ln = lines.line();
    if (f.size() == 1 && f[0] == "map") break;
    if (f.size() == 2 && f[0] == "type") {
      type = true;
      continue;
    }
    if (f.size() == 2 && (f[0] == "height" || f[0] == "width")) {
      int v = 0;
      if (!parse_int(f[1], v) || v < 1 || v > kMaxSide)
        throw InputError(at_line(file, ln), "expected " + std::string(f[0]) + " in [1, " +
                                                std::to_string(kMaxSide) + "], got '" +
                                                excerpt(f[1], 40) + "'");
      (f[0] == "height" ? height : width) = v;
      continue;
    }
    throw InputError(at_line(file, ln),
                     "expected a header line 'type octile', 'height H', 'width W' or 'map', got '" +
                         excerpt(l, 40) + "'");
  }
  const int map_line = lines.line();
  if (!type)
    throw InputError(at_line(file, map_line), "missing header line 'type octile' before 'map'");
  if (height < 0)
    throw InputError(at_line(file, map_line), "missing header line 'height H' before 'map'");
  if (width < 0)
    throw InputError(at_line(file, map_line), "missing header line 'width W' before 'map'");
  if (static_cast<long long>(width) * height > kMaxCells)
    throw InputError(at_line(file, map_line), "map of " + std::to_string(width) + "x" +
                                                  std::to_string(height) + " cells is too large: at most " +
                                                  std::to_string(kMaxCells) + " (4096x4096)");
  // Rows of W characters and a line end each: a file too short for them is
  // truncated, found before the grid is allocated.
  if (static_cast<long long>(text.size()) < static_cast<long long>(width) * height)
    throw InputError(at_line(file, map_line), "truncated: the header says " + std::to_string(width) + "x" +
                                                  std::to_string(height) + ", the file has " +
                                                  std::to_string(text.size()) + " bytes");

  static const auto table = movingai_table();
  Grid grid(width, height, conn);
  for (int y = 0; y < height; ++y) {
    if (!lines.next(l))
      throw InputError(at_line(file, lines.line() + 1), "truncated: the header says height " +
                                                            std::to_string(height) + ", found " +
                                                            std::to_string(y) + " rows");
    if (static_cast<int>(l.size()) != width)
      throw InputError(at_line(file, lines.line()),
                       "row " + std::to_string(y) + " has " + std::to_string(l.size()) +
                           " characters, the header says width " + std::to_string(width));
    for (int x = 0; x < width; ++x) {
      const std::uint8_t k = table[static_cast<unsigned char>(l[static_cast<size_t>(x)])];
      if (k == 1)
        grid.set_blocked({x, y}, true);
      else if (k == 2)
        throw InputError(at_col(file, lines.line(), x + 1),
                         "unknown map character " + shown(l[static_cast<size_t>(x)]) +
                             " (passable: . G S; blocked: @ O T W)");
    }
  }
  while (lines.next(l))
    if (!fields(l).empty())
      throw InputError(at_line(file, lines.line()),
                       "more rows than the header's height " + std::to_string(height));
  return grid;
}

Grid read_movingai_map(const std::string& file, Connectivity conn) {
  return parse_movingai_map(read_bytes(file), file, conn);
}

// ---------------------------------------------------------------- scenarios

Scenario parse_scenario(const std::string& text, const std::string& file) {
  Scenario sc;
  Lines lines(text);
  std::string_view l;
  bool first = true;
  std::vector<int> decimals;  // printed decimals of each length (-1: exponent form)
  while (lines.next(l)) {
    const auto f = fields(l);
    if (f.empty()) continue;
    const int ln = lines.line();
    if (first) {
      first = false;
      if (f[0] == "version") {
        if (f.size() != 2) throw InputError(at_line(file, ln), "expected 'version V'");
        sc.version = std::string(f[1]);
        continue;
      }
    }
    if (f.size() != 9)
      throw InputError(at_line(file, ln),
                       "expected 9 fields (bucket map width height start_x start_y goal_x goal_y "
                       "optimal_length), found " +
                           std::to_string(f.size()));
    ScenarioQuery q;
    q.line = ln;
    q.map = std::string(f[1]);
    int* ints[] = {&q.bucket, &q.width, &q.height, &q.start.x, &q.start.y, &q.goal.x, &q.goal.y};
    const size_t at[] = {0, 2, 3, 4, 5, 6, 7};
    const char* names[] = {"bucket", "width", "height", "start_x", "start_y", "goal_x", "goal_y"};
    for (size_t k = 0; k < 7; ++k)
      if (!parse_int(f[at[k]], *ints[k]) || *ints[k] < 0)
        throw InputError(at_line(file, ln), std::string("expected a non-negative integer ") +
                                                names[k] + ", got '" + excerpt(f[at[k]], 40) + "'");
    if (q.width < 1 || q.height < 1 || q.width > kMaxSide || q.height > kMaxSide)
      throw InputError(at_line(file, ln), "map size " + std::to_string(q.width) + "x" +
                                              std::to_string(q.height) + " is out of range");
    auto inside = [&](Cell c) { return c.x < q.width && c.y < q.height; };
    if (!inside(q.start) || !inside(q.goal))
      throw InputError(at_line(file, ln), "start or goal outside the " + std::to_string(q.width) +
                                              "x" + std::to_string(q.height) + " map");
    const std::string len(f[8]);
    char* end = nullptr;
    q.optimal = std::strtod(len.c_str(), &end);
    if (end != len.c_str() + len.size() || !std::isfinite(q.optimal) || q.optimal < 0)
      throw InputError(at_line(file, ln),
                       "expected a non-negative optimal length, got '" + len + "'");
    const auto dot = len.find('.');
    if (len.find_first_of("eE") != std::string::npos)
      decimals.push_back(-1);
    else
      decimals.push_back(dot == std::string::npos ? 0 : static_cast<int>(len.size() - dot - 1));
    sc.queries.push_back(std::move(q));
  }
  if (sc.queries.empty()) throw InputError(file, "no queries in the scenario file");
  const bool fixed = decimals[0] >= 1 && std::all_of(decimals.begin(), decimals.end(),
                                                     [&](int d) { return d == decimals[0]; });
  for (auto& q : sc.queries) {
    double tol;
    if (fixed) {
      tol = 0.5 * std::pow(10.0, -decimals[0]);
    } else {
      const double e = q.optimal > 0 ? std::floor(std::log10(q.optimal)) : 0.0;
      tol = std::pow(10.0, e - 5.0);
    }
    q.tolerance = tol + 1e-9 * std::max(1.0, q.optimal);
  }
  return sc;
}

Scenario read_scenario(const std::string& file) { return parse_scenario(read_bytes(file), file); }

std::string find_scenario_map(const std::string& scen_file, const std::string& map_field) {
  const fs::path scen(scen_file);
  const fs::path dir = scen.parent_path();
  // The map field may name a file in the scenario's folder or below it, never
  // one outside (an absolute path or "..": the scenario would read any file).
  const fs::path field = fs::path(map_field).lexically_normal();
  std::vector<fs::path> candidates;
  if (!field.is_absolute() && !field.empty() && *field.begin() != "..") candidates.push_back(dir / field);
  candidates.push_back(dir / fs::path(map_field).filename());
  if (scen.extension() == ".scen") candidates.push_back(dir / scen.stem());
  std::string tried;
  std::error_code ec;
  for (const auto& c : candidates) {
    if (fs::is_regular_file(c, ec)) return c.string();
    tried += (tried.empty() ? "" : ", ") + c.string();
  }
  throw InputError(
      scen_file, "cannot find the map '" + excerpt(map_field, 80) + "' (tried " + tried + "); pass --map FILE");
}

// ---------------------------------------------------------------- images

namespace {

// PGM tokens: white space and '#' comments skipped, lines counted.
struct PgmReader {
  const std::string& data;
  const std::string& file;
  size_t pos = 0;
  int line = 1;
  void skip() {
    while (pos < data.size()) {
      const char c = data[pos];
      if (c == '#') {
        while (pos < data.size() && data[pos] != '\n') ++pos;
      } else if (c == '\n') {
        ++line, ++pos;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f') {
        ++pos;
      } else {
        break;
      }
    }
  }
  long long number(const char* what, long long lo, long long hi) {
    skip();
    if (pos >= data.size())
      throw InputError(at_line(file, line), std::string("truncated: expected ") + what);
    long long v = 0;
    const size_t start = pos;
    while (pos < data.size() && data[pos] >= '0' && data[pos] <= '9' && v <= hi)
      v = v * 10 + (data[pos++] - '0');
    if (pos == start || v < lo || v > hi ||
        (pos < data.size() && !std::isspace(static_cast<unsigned char>(data[pos])) &&
         data[pos] != '#'))
      throw InputError(at_line(file, line), std::string("expected ") + what + " in [" +
                                                std::to_string(lo) + ", " + std::to_string(hi) +
                                                "]");
    return v;
  }
};

GrayImage read_pgm(const std::string& data, const std::string& file) {
  PgmReader r{data, file};
  const bool binary = data[1] == '5';
  r.pos = 2;
  GrayImage img;
  img.width = static_cast<int>(r.number("the image width", 1, kMaxSide));
  img.height = static_cast<int>(r.number("the image height", 1, kMaxSide));
  const long long maxval = r.number("maxval", 1, 65535);
  const size_t n = static_cast<size_t>(img.width) * static_cast<size_t>(img.height);
  if (static_cast<long long>(n) > kMaxCells)
    throw InputError(at_line(file, r.line), "image of " + std::to_string(img.width) + "x" +
                                                std::to_string(img.height) + " pixels is too large: at most " +
                                                std::to_string(kMaxCells) + " (4096x4096)");
  // Every ASCII pixel takes a digit and a separator: a shorter file is
  // truncated, found before the pixels are allocated.
  if (!binary && data.size() - std::min(r.pos, data.size()) < 2 * n - 1)
    throw InputError(at_line(file, r.line), "truncated: " + std::to_string(img.width) + "x" +
                                                std::to_string(img.height) + " pixels need at least " +
                                                std::to_string(2 * n - 1) + " bytes of pixel text");
  auto scale = [&](long long v) {
    return static_cast<float>(255.0 * static_cast<double>(v) / maxval);
  };
  if (binary) {
    if (r.pos >= data.size()) throw InputError(at_line(file, r.line), "truncated: no pixel data");
    if (data[r.pos] == '\n') ++r.line;
    ++r.pos;  // the single white-space character after maxval
    const size_t bytes = maxval < 256 ? 1 : 2;
    const size_t have = data.size() - r.pos;
    if (have < n * bytes)
      throw InputError(at_line(file, r.line),
                       "truncated: the pixel data has " + std::to_string(have) + " bytes, " +
                           std::to_string(img.width) + "x" + std::to_string(img.height) +
                           " pixels need " + std::to_string(n * bytes));
    img.value.resize(n);
    const auto* p = reinterpret_cast<const unsigned char*>(data.data() + r.pos);
    for (size_t i = 0; i < n; ++i) {
      const long long v = bytes == 1 ? p[i] : (p[2 * i] << 8 | p[2 * i + 1]);
      if (v > maxval)
        throw InputError(file, "pixel " + std::to_string(i) + " is " + std::to_string(v) +
                                   ", above maxval " + std::to_string(maxval));
      img.value[i] = scale(v);
    }
  } else {
    img.value.resize(n);
    for (size_t i = 0; i < n; ++i) img.value[i] = scale(r.number("a pixel value", 0, maxval));
  }
  return img;
}

GrayImage read_png(const std::string& data, const std::string& file) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, data.data(), data.size()))
    throw InputError(file, std::string("not a readable PNG: ") + png.message);
  png.format = PNG_FORMAT_RGBA;
  if (png.width < 1 || png.height < 1 ||
      static_cast<long long>(png.width) * png.height > kMaxCells) {
    const std::string size = std::to_string(png.width) + "x" + std::to_string(png.height);
    png_image_free(&png);
    throw InputError(file, "image of " + size + " pixels is out of range: at most " +
                               std::to_string(kMaxCells) + " (4096x4096)");
  }
  std::vector<unsigned char> rgba(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, rgba.data(), 0, nullptr))
    throw InputError(file, std::string("not a readable PNG: ") + png.message);
  GrayImage img;
  img.width = static_cast<int>(png.width);
  img.height = static_cast<int>(png.height);
  const size_t n = static_cast<size_t>(img.width) * static_cast<size_t>(img.height);
  img.value.resize(n);
  for (size_t i = 0; i < n; ++i)
    img.value[i] = static_cast<float>(rgba[4 * i] + rgba[4 * i + 1] + rgba[4 * i + 2]) / 3.0f;
  return img;
}

}  // namespace

GrayImage read_image(const std::string& file) {
  const std::string data = read_bytes(file);
  if (data.size() >= 2 && data[0] == 'P' && (data[1] == '2' || data[1] == '5'))
    return read_pgm(data, file);
  if (data.size() >= 8 && std::memcmp(data.data(), "\x89PNG\r\n\x1a\n", 8) == 0)
    return read_png(data, file);
  throw InputError(file, "unsupported image format: expected a PGM (P2, P5) or a PNG");
}

// ---------------------------------------------------------------- ROS map_server

Vec2 RosMap::world_of(const Vec2& p) const {
  const Vec2 local(resolution * (p.x() + 0.5), resolution * (grid.height() - 0.5 - p.y()));
  const double c = std::cos(origin_yaw), s = std::sin(origin_yaw);
  return {origin_x + c * local.x() - s * local.y(), origin_y + s * local.x() + c * local.y()};
}

Cell RosMap::cell_of_world(const Vec2& w) const {
  const double c = std::cos(origin_yaw), s = std::sin(origin_yaw);
  const double dx = w.x() - origin_x, dy = w.y() - origin_y;
  const double lx = (c * dx + s * dy) / resolution, ly = (-s * dx + c * dy) / resolution;
  return cell_of(Vec2(lx - 0.5, grid.height() - 0.5 - ly));
}

namespace {

std::string yaml_where(const std::string& file, const YAML::Mark& m) {
  if (m.is_null()) return file;
  return at_col(file, m.line + 1, m.column + 1);
}

double yaml_number(const YAML::Node& n, const std::string& key, const std::string& file) {
  try {
    const double v = n.as<double>();
    if (std::isfinite(v)) return v;
  } catch (const YAML::Exception&) {
  }
  throw InputError(yaml_where(file, n.Mark()), "expected a number for '" + key + "'");
}

}  // namespace

RosMap read_ros_map(const std::string& yaml_file, Uncertain uncertain, Connectivity conn) {
  YAML::Node doc;
  try {
    doc = YAML::Load(read_bytes(yaml_file));
  } catch (const YAML::ParserException& e) {
    throw InputError(yaml_where(yaml_file, e.mark), "malformed YAML: " + e.msg);
  }
  if (!doc.IsMap())
    throw InputError(at_line(yaml_file, 1), "expected a mapping of map_server keys");
  const std::vector<std::string> known = {"image",           "resolution",  "origin", "negate",
                                          "occupied_thresh", "free_thresh", "mode"};
  RosMap m;
  std::string image;
  YAML::Mark image_mark = YAML::Mark::null_mark();
  bool has[3] = {false, false, false};
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    const YAML::Node k = it->first, v = it->second;
    const std::string key = k.IsScalar() ? k.Scalar() : "";
    const std::string where = yaml_where(yaml_file, k.Mark());
    if (key == "image") {
      if (!v.IsScalar() || v.Scalar().empty())
        throw InputError(yaml_where(yaml_file, v.Mark()), "expected the image file name");
      image = v.Scalar();
      image_mark = v.Mark();
      has[0] = true;
    } else if (key == "resolution") {
      m.resolution = yaml_number(v, key, yaml_file);
      if (m.resolution <= 0)
        throw InputError(yaml_where(yaml_file, v.Mark()),
                         "'resolution' must be positive (metres per cell)");
      has[1] = true;
    } else if (key == "origin") {
      if (!v.IsSequence() || v.size() != 3)
        throw InputError(yaml_where(yaml_file, v.Mark()), "expected 'origin' as [x, y, yaw]");
      m.origin_x = yaml_number(v[0], key, yaml_file);
      m.origin_y = yaml_number(v[1], key, yaml_file);
      m.origin_yaw = yaml_number(v[2], key, yaml_file);
      has[2] = true;
    } else if (key == "negate") {
      bool b = false;
      if (v.IsScalar() && (v.Scalar() == "0" || v.Scalar() == "1"))
        b = v.Scalar() == "1";
      else if (!YAML::convert<bool>::decode(v, b))
        throw InputError(yaml_where(yaml_file, v.Mark()), "expected 'negate' as 0 or 1");
      m.negate = b;
    } else if (key == "occupied_thresh" || key == "free_thresh") {
      const double t = yaml_number(v, key, yaml_file);
      if (t < 0 || t > 1)
        throw InputError(yaml_where(yaml_file, v.Mark()), "'" + key + "' must be in [0, 1]");
      (key == "free_thresh" ? m.free_thresh : m.occupied_thresh) = t;
    } else if (key == "mode") {
      if (!v.IsScalar() ||
          (v.Scalar() != "trinary" && v.Scalar() != "scale" && v.Scalar() != "raw"))
        throw InputError(yaml_where(yaml_file, v.Mark()),
                         "expected 'mode' as trinary, scale or raw");
      m.mode = v.Scalar();
    } else {
      const std::string hint = nearest(key, known);
      throw InputError(where, "unknown key '" + key + "'" +
                                  (hint.empty() ? "" : " (did you mean '" + hint + "'?)") +
                                  "; known: image, resolution, origin, negate, occupied_thresh, "
                                  "free_thresh, mode");
    }
  }
  const char* required[] = {"image", "resolution", "origin"};
  for (int k = 0; k < 3; ++k)
    if (!has[k]) throw InputError(yaml_file, std::string("missing key '") + required[k] + "'");
  if (m.free_thresh > m.occupied_thresh)
    throw InputError(yaml_file, "free_thresh is above occupied_thresh");

  const fs::path img_path =
      fs::path(image).is_absolute() ? fs::path(image) : fs::path(yaml_file).parent_path() / image;
  m.image = img_path.lexically_normal().string();
  std::error_code ec;
  if (!fs::exists(m.image, ec))
    throw InputError(yaml_where(yaml_file, image_mark), "image '" + m.image + "' not found");
  if (const std::string kind = special_file_kind(fs::canonical(m.image, ec).string()); !kind.empty())
    throw InputError(yaml_where(yaml_file, image_mark), "image '" + m.image + "' is " + kind + ", not a regular file");
  const GrayImage img = read_image(m.image);

  m.grid = Grid(img.width, img.height, conn);
  const bool raw = m.mode == "raw";
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      double c = img.value[static_cast<size_t>(y) * static_cast<size_t>(img.width) +
                           static_cast<size_t>(x)];
      if (m.negate) c = 255.0 - c;
      double p;
      bool unknown = false;
      if (raw) {
        const double v = std::round(c);
        unknown = v > 100.0;
        p = v / 100.0;
      } else {
        p = (255.0 - c) / 255.0;
      }
      bool blocked;
      if (!unknown && p > m.occupied_thresh)
        blocked = true;
      else if (!unknown && p < m.free_thresh)
        blocked = false;
      else {
        ++m.uncertain_cells;
        blocked = uncertain == Uncertain::blocked;
      }
      if (blocked) m.grid.set_blocked({x, y}, true);
    }
  return m;
}

}  // namespace foresight::worlds
