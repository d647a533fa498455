#include "experiments/pedestrians.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "core/error.hpp"
#include "core/random.hpp"
#include "estimators/estimator.hpp"
#include "experiments/recorder.hpp"
#include "experiments/summary.hpp"
#include "experiments/tracking.hpp"

namespace foresight::experiments {

namespace {

ParamSpecs study_params() {
  return {
      param::string("name", "pedestrians", "study name"),
      param::string("description", "", "free text"),
      param::choice("kind", "pedestrians", {"pedestrians"}, "filters on recorded pedestrian tracks"),
      param::integer("seed", 1, 0, 9.2e18, "seed of the particle filters' streams"),
      param::integer("observed", 8, 2, 1000, "observed positions per window"),
      param::integer("predicted", 12, 1, 1000, "predicted positions per window"),
      param::integer("stride", 1, 1, 1000000, "row steps between window starts"),
  };
}

ParamSpecs scene_params() {
  return {
      param::string("label", "", "scene name in tables"),
      param::string("file", "", "frame id x y file, relative to the experiment file"),
      param::number("dt", 0.4, 1e-9, 1e6, "seconds per row step"),
      param::integer("frame_step", 10, 1, 1000000, "frames between consecutive rows of a track"),
  };
}

using Track = std::vector<Vec2>;

// Reads `frame id x y` rows and cuts them into tracks of consecutive frames.
std::vector<Track> read_tracks(const std::string& file, int frame_step) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, "cannot read the scene file");
  struct Open {
    double frame;
    size_t track;
  };
  std::map<std::string, Open> open;
  std::vector<Track> tracks;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::istringstream is(line);
    double frame, x, y;
    std::string id, extra;
    if (!(is >> frame >> id >> x >> y) || (is >> extra) || !std::isfinite(frame) ||
        !std::isfinite(x) || !std::isfinite(y))
      throw InputError(file + ":" + std::to_string(n), "expected 'frame id x y' with 4 numbers");
    auto it = open.find(id);
    if (it != open.end() && frame < it->second.frame)
      throw InputError(file + ":" + std::to_string(n), "frames of id " + id + " go backwards");
    if (it == open.end() || frame - it->second.frame != frame_step) {
      tracks.emplace_back();
      open[id] = {frame, tracks.size() - 1};
      it = open.find(id);
    }
    it->second.frame = frame;
    tracks[it->second.track].push_back(Vec2(x, y));
  }
  return tracks;
}

struct SceneData {
  std::vector<Track> tracks;
};

// Where windows start: (track, first index).
std::vector<std::pair<size_t, size_t>> windows(const std::vector<Track>& tracks, int length, int stride) {
  std::vector<std::pair<size_t, size_t>> w;
  for (size_t t = 0; t < tracks.size(); ++t)
    for (size_t i = 0; i + size_t(length) <= tracks[t].size(); i += size_t(stride)) w.push_back({t, i});
  return w;
}

}  // namespace

bool is_pedestrians(const json& doc) {
  return doc.is_object() && doc.contains("kind") && doc["kind"] == "pedestrians";
}

PedestrianSpec load_pedestrians(const std::string& file, const json& doc, const Plugins& plugins) {
  const Location root{file, ""};
  PedestrianSpec spec;
  spec.file = file;
  spec.source = doc;
  json top = doc;
  for (const char* k : {"scenes", "filters"})
    if (!top.contains(k) || !top[k].is_array() || top[k].empty())
      input_error(root.child(k), std::string("a pedestrians study needs a non-empty list \"") + k + "\"");
  const json scenes = top["scenes"], filters = top["filters"];
  top.erase("scenes");
  top.erase("filters");
  const json t = resolve_params(study_params(), top, root, plugins.lookup());
  spec.name = t["name"];
  spec.description = t["description"];
  spec.observed = t["observed"];
  spec.predicted = t["predicted"];
  spec.stride = t["stride"];
  spec.seed = t["seed"].get<std::uint64_t>();
  const std::filesystem::path base = std::filesystem::path(file).parent_path();
  for (size_t i = 0; i < scenes.size(); ++i) {
    const Location at = root.child("scenes").child(i);
    const json s = resolve_params(scene_params(), scenes[i], at, plugins.lookup());
    PedestrianScene sc;
    sc.file = s["file"];
    if (sc.file.empty()) input_error(at.child("file"), "a scene needs its file");
    sc.file = (base / sc.file).lexically_normal().string();
    sc.label = s["label"].get<std::string>().empty() ? std::filesystem::path(sc.file).stem().string()
                                                     : s["label"].get<std::string>();
    sc.dt = s["dt"];
    sc.frame_step = s["frame_step"];
    if (!std::filesystem::exists(sc.file)) input_error(at.child("file"), "no such file: " + sc.file);
    spec.scenes.push_back(sc);
  }
  const std::vector<json> given = filter_list(filters, root.child("filters"), plugins, spec.filters);
  spec.registry = &plugins.estimators;
  for (size_t f = 0; f < given.size(); ++f) {
    json e = given[f];
    const Location at = root.child("filters").child(f).child("estimator");
    const PluginInfo& info = *plugins.estimators.find(e["type"].get<std::string>());
    bool has_motion = false;
    for (const auto& p : info.params) has_motion |= p.name == "motion";
    if (!e.contains("motion") && has_motion) e["motion"] = "cv";
    spec.estimators.push_back(resolve_plugin("estimator", e, at, plugins.lookup()));
    if (spec.estimators.back().value("motion", "") == "cv_bounce")
      input_error(at.child("motion"), "cv_bounce needs a grid's walls; pedestrians walk in the open");
    auto est = plugins.estimators.make(spec.estimators.back());
    if (!est->capabilities().position_measurements)
      input_error(at.child("measurement"), "pedestrian tracks are positions");
    estimators::TrackSetup setup;
    setup.dt = spec.scenes.front().dt;
    try {
      (void)estimators::make_track(std::move(est), setup);
    } catch (const InputError& err) {
      input_error(at, err.what());
    }
  }
  for (const auto& sc : spec.scenes) (void)read_tracks(sc.file, sc.frame_step);  // errors before any run
  return spec;
}

std::vector<PedestrianScore> run_pedestrians(const PedestrianSpec& spec, int jobs,
                                             const std::string& db, const std::string& command,
                                             const ProgressFn& progress) {
  std::vector<SceneData> data;
  for (const auto& sc : spec.scenes) data.push_back({read_tracks(sc.file, sc.frame_step)});
  const int nf = static_cast<int>(spec.filters.size()) + 1;  // + the baseline
  const long long total = static_cast<long long>(spec.scenes.size()) * nf;
  std::vector<PedestrianScore> scores(static_cast<size_t>(total));
  std::unique_ptr<Recorder> recorder;
  if (!db.empty()) {
    RecordHeader h;
    h.name = spec.name;
    h.file = spec.file;
    h.seed = spec.seed;
    h.source = spec.source;
    for (size_t s = 0; s < spec.scenes.size(); ++s)
      h.configs.push_back({int(s), spec.scenes[s].label, json::object(),
                           {{"file", spec.scenes[s].file}, {"dt", spec.scenes[s].dt},
                            {"filters", spec.estimators}}});
    h.methods = spec.filters;
    h.set_digest();
    recorder = std::make_unique<Recorder>(db, h, command);
  }
  const int obs = spec.observed, pred = spec.predicted;
  parallel_for(
      total, jobs,
      [&](long long i) {
        const int s = static_cast<int>(i / nf), f = static_cast<int>(i % nf) - 1;
        const PedestrianScene& sc = spec.scenes[size_t(s)];
        const auto& tracks = data[size_t(s)].tracks;
        Moments ade, fde;
        long long faults = 0;
        std::vector<Vec2> means(static_cast<size_t>(pred));
        std::vector<Mat2> covs(static_cast<size_t>(pred));
        std::unique_ptr<estimators::Track> filter;
        for (const auto& [t, first] : windows(tracks, obs + pred, spec.stride)) {
          const Vec2* w = tracks[t].data() + first;
          if (f < 0) {
            const Vec2 v = w[obs - 1] - w[obs - 2];
            for (int k = 1; k <= pred; ++k) means[size_t(k - 1)] = w[obs - 1] + k * v;
          } else {
            estimators::TrackSetup c;
            c.dt = sc.dt;
            c.seed = derive_seed(spec.seed, static_cast<std::uint64_t>(s), t * 100000 + first,
                                 "pedestrians");
            filter = estimators::make_track(spec.registry->make(spec.estimators[size_t(f)]), c);
            filter->start(w[0]);
            for (int k = 1; k < obs; ++k) {
              faults += filter->predict(sc.dt) == estimators::Outcome::repaired;
              faults += filter->update(w[k]) == estimators::Outcome::repaired;
            }
            filter->predict_positions(pred, sc.dt, means.data(), covs.data());
          }
          double sum = 0;
          for (int k = 0; k < pred; ++k) sum += (means[size_t(k)] - w[obs + k]).norm();
          ade.add(sum / pred);
          fde.add((means[size_t(pred - 1)] - w[obs + pred - 1]).norm());
        }
        PedestrianScore& r = scores[size_t(i)];
        r.scene = s;
        r.filter = f;
        r.windows = ade.n;
        r.ade = ade.mean();
        r.fde = fde.mean();
        r.ade_half = ade.half95();
        r.fde_half = fde.half95();
        r.faults = faults;
        if (recorder) recorder->add(r);
      },
      progress);
  return scores;
}

json summarize_pedestrians(const PedestrianSpec& spec, const std::vector<PedestrianScore>& scores) {
  json groups = json::array();
  for (const auto& r : scores) {
    json g = {{"config", {{"label", spec.scenes[size_t(r.scene)].label}}},
              {"method", r.filter < 0 ? "CV (last two)" : spec.filters[size_t(r.filter)]},
              {"windows", r.windows},
              {"ade_mean", number_or_null(r.ade)},
              {"ade_ci95_half", number_or_null(r.ade_half)},
              {"fde_mean", number_or_null(r.fde)},
              {"fde_ci95_half", number_or_null(r.fde_half)},
              {"faults", r.faults}};
    if (r.filter >= 0) g["estimator"] = spec.estimators[size_t(r.filter)];
    groups.push_back(g);
  }
  return {{"experiment", spec.name}, {"kind", "pedestrians"}, {"version", version_string()},
          {"observed", spec.observed}, {"predicted", spec.predicted}, {"groups", groups}};
}

std::string pedestrians_markdown(const PedestrianSpec& spec, const json& summary) {
  std::string md = "# " + spec.name + "\n\n";
  if (!spec.description.empty()) md += spec.description + "\n\n";
  md += "ADE / FDE in metres (mean over windows) of " + std::to_string(spec.predicted) +
        " predicted positions after " + std::to_string(spec.observed) +
        " observed ones; windows = every " + std::to_string(spec.stride) + " row step(s).\n\n";
  md += "| method |";
  for (const auto& sc : spec.scenes) md += " " + sc.label + " |";
  md += " mean |\n|---|";
  for (size_t s = 0; s <= spec.scenes.size(); ++s) md += "---|";
  md += "\n";
  const size_t nf = spec.filters.size() + 1;
  for (size_t f = 0; f < nf; ++f) {
    md += "| " + summary["groups"][f]["method"].get<std::string>() + " |";
    double a = 0, d = 0;
    for (size_t s = 0; s < spec.scenes.size(); ++s) {
      const json& g = summary["groups"][s * nf + f];
      const double ga = g["ade_mean"].is_number() ? g["ade_mean"].get<double>() : std::nan("");
      const double gf = g["fde_mean"].is_number() ? g["fde_mean"].get<double>() : std::nan("");
      md += " " + fixed(ga, 2) + " / " + fixed(gf, 2) + " |";
      a += ga / double(spec.scenes.size());
      d += gf / double(spec.scenes.size());
    }
    md += " " + fixed(a, 2) + " / " + fixed(d, 2) + " |\n";
  }
  md += "\nWindows per scene:";
  for (size_t s = 0; s < spec.scenes.size(); ++s)
    md += " " + spec.scenes[s].label + " " +
          std::to_string(summary["groups"][s * nf]["windows"].get<long long>()) + ";";
  md.back() = '.';
  md += "\n";
  return md;
}

}  // namespace foresight::experiments
