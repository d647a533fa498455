#include "experiments/episode/episode.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>

#include <zlib.h>

#include "experiments/rows.hpp"

namespace foresight::experiments {

namespace {
// A compact JSON writer for traces (large worlds record millions of numbers:
// no intermediate json objects).
struct Writer {
  std::string out;
  void num(double v, int digits) {
    if (!std::isfinite(v)) {
      out += "null";
      return;
    }
    char b[40];
    auto r = std::to_chars(b, b + sizeof b, v, std::chars_format::fixed, digits);
    char* e = r.ptr;
    if (digits > 0) {
      while (e[-1] == '0') --e;
      if (e[-1] == '.') --e;
    }
    if (e - b == 2 && b[0] == '-' && b[1] == '0') {
      out += '0';
      return;
    }
    out.append(b, e);
  }
  void integer(long long v) { out += std::to_string(v); }
  void floats(const std::vector<float>& v, int digits) {
    out += '[';
    for (size_t i = 0; i < v.size(); ++i) {
      if (i) out += ',';
      num(v[i], digits);
    }
    out += ']';
  }
  void cell(Cell c) { out += "[" + std::to_string(c.x) + "," + std::to_string(c.y) + "]"; }
};

void tick_text(Writer& w, const TraceTick& t, bool full) {
  w.out += "{\"t\":";
  w.integer(t.tick);
  w.out += ",\"r\":";
  w.cell(t.robot);
  w.out += ",\"o\":";
  w.floats(t.truth, 2);
  if (full) {
    w.out += ",\"z\":";
    w.floats(t.measured, 2);
    w.out += ",\"e\":[";
    for (size_t i = 0; i + 4 < t.estimate.size(); i += 5) {
      if (i) w.out += ',';
      if (!std::isfinite(t.estimate[i])) {
        w.out += "null";
        continue;
      }
      w.out += '[';
      for (size_t j = 0; j < 5; ++j) {
        if (j) w.out += ',';
        w.num(t.estimate[i + j], j < 2 ? 2 : 3);
      }
      w.out += ']';
    }
    w.out += "],\"b\":[";
    for (size_t i = 0; i < t.blocked.size(); ++i) {
      if (i) w.out += ',';
      w.integer(t.blocked[i]);
    }
    w.out += ']';
    if (t.replanned) {
      w.out += ",\"s\":\"" + t.status + "\",\"p\":[";
      for (size_t i = 0; i < t.plan.size(); ++i) {
        if (i) w.out += ',';
        w.integer(t.plan[i].x);
        w.out += ',';
        w.integer(t.plan[i].y);
      }
      w.out += ']';
    }
  }
  w.out += '}';
}

}  // namespace

std::string episode_text(const EpisodeTrace& e, const TrialResult& r) {
  Writer w;
  w.out.reserve(1024 + e.ticks.size() * (64 + 40 * (e.ticks.empty() ? 0 : e.ticks[0].truth.size())));
  w.out += "{\"format\":\"";
  w.out += kEpisodeFormat;
  w.out += "\",\"width\":" + std::to_string(e.width) + ",\"height\":" + std::to_string(e.height) + ",\"start\":";
  w.cell(e.start);
  w.out += ",\"goal\":";
  w.cell(e.goal);
  w.out += ",\"static\":[";
  for (size_t i = 0; i < e.statics.size(); ++i) {
    if (i) w.out += ',';
    w.integer(e.statics[i]);
  }
  w.out += "],\"horizon\":" + std::to_string(e.horizon) + ",\"ticks\":[";
  for (size_t i = 0; i < e.ticks.size(); ++i) {
    if (i) w.out += ',';
    tick_text(w, e.ticks[i], true);
  }
  w.out += "],\"last\":";
  tick_text(w, e.last, false);
  w.out += ",\"result\":" + json{{"success", r.success}, {"failure", r.failure}, {"ticks", r.ticks},
                                 {"path_length", r.path_length}, {"plans", r.plans}}.dump();
  w.out += '}';
  return w.out;
}

json episode_json(const EpisodeTrace& e, const TrialResult& r) { return json::parse(episode_text(e, r)); }

std::string deflate_text(const std::string& text) {
  uLongf n = compressBound(static_cast<uLong>(text.size()));
  std::string out(n, '\0');
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(text.data()),
                static_cast<uLong>(text.size()), 1) != Z_OK)
    throw std::runtime_error("zlib: compression failed");
  out.resize(n);
  return out;
}

std::string inflate_text(const std::string& data) {
  z_stream zs{};
  if (inflateInit(&zs) != Z_OK) throw std::runtime_error("zlib: cannot start decompression");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  std::string out;
  char buf[1 << 16];
  int rc = Z_OK;
  while (rc == Z_OK) {
    zs.next_out = reinterpret_cast<Bytef*>(buf);
    zs.avail_out = sizeof buf;
    rc = inflate(&zs, Z_NO_FLUSH);
    out.append(buf, sizeof buf - zs.avail_out);
    if (rc == Z_BUF_ERROR && zs.avail_in == 0) break;
  }
  inflateEnd(&zs);
  if (rc != Z_STREAM_END) throw std::runtime_error("zlib: corrupt or truncated episode data");
  return out;
}

}  // namespace foresight::experiments
