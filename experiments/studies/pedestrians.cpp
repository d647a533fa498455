#include "experiments/studies/pedestrians.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <tuple>

#include "core/error.hpp"
#include "core/input.hpp"
#include "core/random.hpp"
#include "estimators/estimator.hpp"
#include "experiments/results/recorder.hpp"
#include "experiments/analysis/statistics.hpp"
#include "experiments/analysis/summary.hpp"
#include "experiments/studies/tracking.hpp"
#include "worlds/replay.hpp"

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
      param::string("group", "", "leave-one-out unit: scenes of one group are tuned without the group "
                                 "(default: the label)"),
      param::boolean("average", true, "counted in the scene average"),
  };
}

using Track = std::vector<Vec2>;

std::vector<Track> read_tracks(const std::string& file, int frame_step) {
  auto rec = worlds::read_pedestrian_recording(file, frame_step);
  std::vector<Track> tracks;
  tracks.reserve(rec.tracks.size());
  for (auto& t : rec.tracks) tracks.push_back(std::move(t.p));
  return tracks;
}

// Where windows start: (track, first index).
std::vector<std::pair<size_t, size_t>> windows(const std::vector<Track>& tracks, int length, int stride) {
  std::vector<std::pair<size_t, size_t>> w;
  for (size_t t = 0; t < tracks.size(); ++t)
    for (size_t i = 0; i + size_t(length) <= tracks[t].size(); i += size_t(stride)) w.push_back({t, i});
  return w;
}

// One method (estimator, or null: the baseline) on one scene's tracks.
PedestrianScore score(const PedestrianSpec& spec, int s, const std::vector<Track>& tracks, const json* e) {
  const PedestrianScene& sc = spec.scenes[size_t(s)];
  const int obs = spec.observed, pred = spec.predicted;
  Moments ade, fde;
  PedestrianScore r;
  std::vector<Vec2> means(static_cast<size_t>(pred));
  std::vector<Mat2> covs(static_cast<size_t>(pred));
  for (const auto& [t, first] : windows(tracks, obs + pred, spec.stride)) {
    const Vec2* w = tracks[t].data() + first;
    if (e == nullptr) {
      const Vec2 v = w[obs - 1] - w[obs - 2];
      for (int k = 1; k <= pred; ++k) means[size_t(k - 1)] = w[obs - 1] + k * v;
    } else {
      estimators::TrackSetup c;
      c.dt = sc.dt;
      c.seed = derive_seed(spec.seed, static_cast<std::uint64_t>(s), t * 100000 + first, "pedestrians");
      auto filter = estimators::make_track(spec.registry->make(*e), c);
      filter->start(w[0]);
      for (int k = 1; k < obs; ++k) {
        r.faults += filter->predict(sc.dt) == estimators::Outcome::repaired;
        r.faults += filter->update(w[k]) == estimators::Outcome::repaired;
      }
      filter->predict_positions(pred, sc.dt, means.data(), covs.data());
    }
    double sum = 0;
    for (int k = 0; k < pred; ++k) sum += (means[size_t(k)] - w[obs + k]).norm();
    ade.add(sum / pred);
    fde.add((means[size_t(pred - 1)] - w[obs + pred - 1]).norm());
    r.window_ade.push_back(static_cast<float>(sum / pred));
  }
  r.scene = s;
  r.windows = ade.n;
  r.ade = ade.mean();
  r.fde = fde.mean();
  r.ade_half = ade.half95();
  r.fde_half = fde.half95();
  return r;
}

}  // namespace

bool is_pedestrians(const json& doc) {
  return doc.is_object() && doc.contains("kind") && doc["kind"] == "pedestrians";
}

PedestrianSpec load_pedestrians(const std::string& file, const json& doc, const Plugins& plugins) {
  const Location root{file, ""};
  PedestrianSpec spec;
  spec.file = file;
  spec.registry = &plugins.estimators;
  spec.source = doc;
  json top = doc;
  for (const char* k : {"scenes", "filters"})
    if (!top.contains(k) || !top[k].is_array() || top[k].empty())
      input_error(root.child(k), std::string("a pedestrians study needs a non-empty list \"") + k + "\"");
  const json scenes = top["scenes"], filters = top["filters"];
  top.erase("scenes");
  top.erase("filters");
  top.erase("plugins");  // plugin libraries: loaded by the command line before the file is read
  json tune = json::object();
  if (top.contains("tune")) {
    tune = top["tune"];
    top.erase("tune");
    if (!tune.is_object() || tune.empty())
      input_error(root.child("tune"), "expected an object of estimator keys and their lists of values");
    for (const auto& [k, v] : tune.items())
      if (!v.is_array() || v.empty()) input_error(root.child("tune").child(k), "expected a non-empty list");
  }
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
    json given = scenes[i];
    std::vector<std::string> files;
    if (given.is_object() && given.contains("files")) {
      const json& fs = given["files"];
      if (!fs.is_array() || fs.empty()) input_error(at.child("files"), "expected a non-empty list of files");
      for (size_t k = 0; k < fs.size(); ++k) {
        if (!fs[k].is_string()) input_error(at.child("files").child(k), "a file name is a string");
        files.push_back(fs[k]);
      }
      given.erase("files");
    }
    const json s = resolve_params(scene_params(), given, at, plugins.lookup());
    if (!s["file"].get<std::string>().empty()) files.insert(files.begin(), s["file"].get<std::string>());
    if (files.empty()) input_error(at.child("file"), "a scene needs its file (or files)");
    PedestrianScene sc;
    for (size_t k = 0; k < files.size(); ++k) {
      const std::string f = (base / files[k]).lexically_normal().string();
      if (!std::filesystem::exists(f)) input_error(at.child("file"), "no such file: " + f);
      sc.files.push_back(f);
    }
    sc.label = s["label"].get<std::string>().empty() ? std::filesystem::path(sc.files[0]).stem().string()
                                                     : s["label"].get<std::string>();
    sc.dt = s["dt"];
    sc.frame_step = s["frame_step"];
    sc.group = s["group"].get<std::string>().empty() ? sc.label : s["group"].get<std::string>();
    sc.average = s["average"];
    spec.scenes.push_back(sc);
  }
  const std::vector<json> given = filter_list(filters, root.child("filters"), plugins, spec.filters);
  for (const auto& [k, v] : tune.items()) spec.tune_keys.push_back(k);
  for (size_t f = 0; f < given.size(); ++f) {
    const Location at = root.child("filters").child(f).child("estimator");
    json e = given[f];
    const PluginInfo& info = *plugins.estimators.find(e["type"].get<std::string>());
    auto declares = [&](const std::string& key) {
      for (const auto& p : info.params)
        if (p.name == key) return true;
      return false;
    };
    if (!e.contains("motion") && declares("motion")) e["motion"] = "cv";
    spec.estimators.push_back(resolve_plugin("estimator", e, at, plugins.lookup()));
    if (spec.estimators.back().value("motion", "") == "cv_bounce")
      input_error(at.child("motion"), "cv_bounce needs a grid's walls; pedestrians walk in the open");
    {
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
    // The grid: every combination of the tune lists the estimator declares
    // (the first key varies slowest; an estimator without a key runs without it).
    std::vector<json> points = {e};
    for (const auto& [k, values] : tune.items()) {
      if (!declares(k)) continue;
      std::vector<json> next;
      for (const auto& pnt : points)
        for (const auto& v : values) {
          json q = pnt;
          q[k] = v;
          next.push_back(q);
        }
      points = std::move(next);
    }
    std::vector<json> resolved;
    for (const auto& pnt : points) {
      try {
        resolved.push_back(resolve_plugin("estimator", pnt, at, plugins.lookup()));
      } catch (const InputError& err) {
        input_error(root.child("tune"), std::string("a grid point does not resolve: ") + err.what());
      }
    }
    spec.grid.push_back(std::move(resolved));
  }
  for (const auto& sc : spec.scenes)
    for (const auto& f : sc.files) (void)read_tracks(f, sc.frame_step);  // errors before any run
  return spec;
}

std::vector<PedestrianScore> run_pedestrians(const PedestrianSpec& spec, int jobs,
                                             const std::string& db, const std::string& command,
                                             const ProgressFn& progress) {
  const size_t ns = spec.scenes.size(), nf = spec.filters.size();
  std::vector<std::vector<Track>> data(ns);
  for (size_t s = 0; s < ns; ++s)
    for (const auto& f : spec.scenes[s].files) {
      auto tr = read_tracks(f, spec.scenes[s].frame_step);
      data[s].insert(data[s].end(), std::make_move_iterator(tr.begin()), std::make_move_iterator(tr.end()));
    }
  const bool tuned = !spec.tune_keys.empty();
  // Every (scene, filter, grid point) once; the baseline once per scene.
  struct Cell {
    int s, f, g;
  };
  std::vector<Cell> cells;
  for (size_t s = 0; s < ns; ++s) {
    cells.push_back({int(s), -1, -1});
    for (size_t f = 0; f < nf; ++f) {
      if (!tuned) {
        cells.push_back({int(s), int(f), -1});
        continue;
      }
      for (size_t g = 0; g < spec.grid[f].size(); ++g) cells.push_back({int(s), int(f), int(g)});
    }
  }
  std::vector<PedestrianScore> all(cells.size());
  parallel_for(
      static_cast<long long>(cells.size()), jobs,
      [&](long long i) {
        const Cell& c = cells[size_t(i)];
        const json* e = c.f < 0 ? nullptr
                        : c.g < 0 ? &spec.estimators[size_t(c.f)]
                                  : &spec.grid[size_t(c.f)][size_t(c.g)];
        all[size_t(i)] = score(spec, c.s, data[size_t(c.s)], e);
        all[size_t(i)].filter = c.f;
        all[size_t(i)].grid_point = c.g;
      },
      progress);
  // Pick: per filter and scene, the grid point best on the averaged scenes of the other groups.
  std::vector<PedestrianScore> scores;
  std::map<std::tuple<int, int, int>, const PedestrianScore*> at;
  for (const auto& r : all) at[{r.scene, r.filter, r.grid_point}] = &r;
  for (size_t s = 0; s < ns; ++s) {
    scores.push_back(*at[{int(s), -1, -1}]);
    for (size_t f = 0; f < nf; ++f) {
      if (!tuned) {
        scores.push_back(*at[{int(s), int(f), -1}]);
        continue;
      }
      int best = 0;
      double best_ade = std::numeric_limits<double>::infinity();
      for (size_t g = 0; g < spec.grid[f].size(); ++g) {
        double sum = 0;
        int n = 0;
        for (size_t o = 0; o < ns; ++o) {
          if (!spec.scenes[o].average || spec.scenes[o].group == spec.scenes[s].group) continue;
          sum += at[{int(o), int(f), int(g)}]->ade;
          ++n;
        }
        const double m = n ? sum / n : std::numeric_limits<double>::infinity();
        if (m < best_ade) {  // strictly: ties go to the earlier grid point
          best_ade = m;
          best = int(g);
        }
      }
      scores.push_back(*at[{int(s), int(f), best}]);
    }
  }
  if (!db.empty()) {
    RecordHeader h;
    h.name = spec.name;
    h.file = spec.file;
    h.seed = spec.seed;
    h.source = spec.source;
    for (size_t s = 0; s < ns; ++s)
      h.configs.push_back({int(s), spec.scenes[s].label, json::object(),
                           {{"files", spec.scenes[s].files}, {"dt", spec.scenes[s].dt},
                            {"filters", spec.estimators}}});
    h.methods = spec.filters;
    h.set_digest();
    Recorder recorder(db, h, command);
    for (const auto& r : scores) recorder.add(r);
  }
  return scores;
}

json summarize_pedestrians(const PedestrianSpec& spec, const std::vector<PedestrianScore>& scores) {
  json groups = json::array();
  const size_t nf = spec.filters.size() + 1;
  for (const auto& r : scores) {
    json g = {{"config", {{"label", spec.scenes[size_t(r.scene)].label}}},
              {"method", r.filter < 0 ? "CV (last two)" : spec.filters[size_t(r.filter)]},
              {"windows", r.windows},
              {"ade_mean", number_or_null(r.ade)},
              {"ade_ci95_half", number_or_null(r.ade_half)},
              {"fde_mean", number_or_null(r.fde)},
              {"fde_ci95_half", number_or_null(r.fde_half)},
              {"faults", r.faults}};
    if (r.filter >= 0)
      g["estimator"] = r.grid_point >= 0 ? spec.grid[size_t(r.filter)][size_t(r.grid_point)]
                                         : spec.estimators[size_t(r.filter)];
    if (r.grid_point >= 0) {
      json chosen = json::object();
      for (const auto& k : spec.tune_keys)
        if (g["estimator"].contains(k)) chosen[k] = g["estimator"][k];
      g["tuned"] = chosen;
    }
    groups.push_back(g);
  }
  // Averages over the averaged scenes (mean of the scenes' means, as the literature reports).
  json averages = json::array();
  std::vector<double> avg_ade(nf, 0.0), avg_fde(nf, 0.0);
  int na = 0;
  for (size_t s = 0; s < spec.scenes.size(); ++s) {
    if (!spec.scenes[s].average) continue;
    ++na;
    for (size_t f = 0; f < nf; ++f) {
      avg_ade[f] += scores[s * nf + f].ade;
      avg_fde[f] += scores[s * nf + f].fde;
    }
  }
  for (size_t f = 0; f < nf; ++f)
    averages.push_back({{"method", groups[f]["method"]}, {"scenes", na},
                        {"ade_mean", number_or_null(avg_ade[f] / na)},
                        {"fde_mean", number_or_null(avg_fde[f] / na)},
                        {"ade_ratio_to_baseline", number_or_null(avg_ade[f] / avg_ade[0])}});
  // Paired tests: every filter against the baseline, per scene, on the per-window ADE.
  json tests = json::array();
  std::vector<double> ps;
  std::vector<std::pair<size_t, size_t>> which;
  for (size_t s = 0; s < spec.scenes.size(); ++s)
    for (size_t f = 1; f < nf; ++f) {
      const auto& a = scores[s * nf + f].window_ade;
      const auto& b = scores[s * nf].window_ade;
      std::vector<double> d(a.size());
      for (size_t i = 0; i < a.size(); ++i) d[i] = double(a[i]) - double(b[i]);
      const Wilcoxon w = wilcoxon_signed_rank(d);
      ps.push_back(w.p);
      which.push_back({s, f});
      tests.push_back({{"scene", spec.scenes[s].label}, {"a", groups[f]["method"]}, {"b", "CV (last two)"},
                       {"windows", w.n}, {"median_diff", number_or_null(w.median_diff)},
                       {"rank_biserial", number_or_null(w.rank_biserial)}, {"p", number_or_null(w.p)}});
    }
  const std::vector<double> adj = holm(ps);
  for (size_t i = 0; i < tests.size(); ++i) tests[i]["p_holm"] = number_or_null(adj[i]);
  // The target: the best filter on the average, against the baseline.
  size_t best = 1;
  for (size_t f = 1; f < nf; ++f)
    if (avg_ade[f] < avg_ade[best]) best = f;
  int better = 0;
  for (size_t s = 0; s < spec.scenes.size(); ++s)
    if (spec.scenes[s].average && scores[s * nf + best].ade < scores[s * nf].ade) ++better;
  json target = nf > 1 ? json{{"best", groups[best]["method"]},
                              {"ade_ratio_to_baseline", number_or_null(avg_ade[best] / avg_ade[0])},
                              {"scenes_better", better}, {"scenes", na}}
                       : json(nullptr);
  return {{"experiment", spec.name}, {"kind", "pedestrians"}, {"version", version_string()},
          {"observed", spec.observed}, {"predicted", spec.predicted}, {"groups", groups},
          {"averages", averages}, {"tests", tests}, {"target", target},
          {"tuned", !spec.tune_keys.empty()}};
}

std::string pedestrians_markdown(const PedestrianSpec& spec, const json& summary) {
  std::string md = "# " + spec.name + "\n\n";
  if (!spec.description.empty()) md += spec.description + "\n\n";
  md += "ADE / FDE in metres (mean over windows) of " + std::to_string(spec.predicted) +
        " predicted positions after " + std::to_string(spec.observed) +
        " observed ones; windows = every " + std::to_string(spec.stride) + " row step(s)";
  if (!spec.tune_keys.empty()) {
    md += "; each filter's";
    for (const auto& k : spec.tune_keys) md += " " + k;
    md += " chosen per scene on the other scenes (leave one scene out)";
  }
  md += ". The average is the mean of the scenes' means";
  bool any_out = false;
  for (const auto& sc : spec.scenes) any_out = any_out || !sc.average;
  if (any_out) {
    md += " (without";
    for (const auto& sc : spec.scenes)
      if (!sc.average) md += " " + sc.label;
    md += ")";
  }
  md += ".\n\n| method |";
  for (const auto& sc : spec.scenes) md += " " + sc.label + " |";
  md += " average |\n|---|";
  for (size_t s = 0; s <= spec.scenes.size(); ++s) md += "---|";
  md += "\n";
  const size_t nf = spec.filters.size() + 1;
  auto num = [](const json& g, const char* k) { return g[k].is_number() ? g[k].get<double>() : std::nan(""); };
  for (size_t f = 0; f < nf; ++f) {
    md += "| " + summary["groups"][f]["method"].get<std::string>() + " |";
    for (size_t s = 0; s < spec.scenes.size(); ++s) {
      const json& g = summary["groups"][s * nf + f];
      md += " " + fixed(num(g, "ade_mean"), 2) + " / " + fixed(num(g, "fde_mean"), 2) + " |";
    }
    const json& a = summary["averages"][f];
    md += " " + fixed(num(a, "ade_mean"), 3) + " / " + fixed(num(a, "fde_mean"), 3) + " |\n";
  }
  if (!spec.tune_keys.empty()) {
    md += "\nChosen parameters (per scene, tuned on the others):\n\n| method |";
    for (const auto& sc : spec.scenes) md += " " + sc.label + " |";
    md += "\n|---|";
    for (size_t s = 0; s < spec.scenes.size(); ++s) md += "---|";
    md += "\n";
    for (size_t f = 1; f < nf; ++f) {
      md += "| " + summary["groups"][f]["method"].get<std::string>() + " |";
      for (size_t s = 0; s < spec.scenes.size(); ++s) {
        const json& g = summary["groups"][s * nf + f];
        std::string t;
        for (const auto& [k, v] : g["tuned"].items()) t += (t.empty() ? "" : ", ") + k + " " + v.dump();
        md += " " + t + " |";
      }
      md += "\n";
    }
  }
  md += "\nPaired tests against the baseline (Wilcoxon signed-rank on the per-window ADE, Holm over "
        "every test): median difference (m) and Holm-adjusted p.\n\n| method |";
  for (const auto& sc : spec.scenes) md += " " + sc.label + " |";
  md += "\n|---|";
  for (size_t s = 0; s < spec.scenes.size(); ++s) md += "---|";
  md += "\n";
  for (size_t f = 1; f < nf; ++f) {
    md += "| " + summary["groups"][f]["method"].get<std::string>() + " |";
    for (size_t s = 0; s < spec.scenes.size(); ++s) {
      const json& t = summary["tests"][s * (nf - 1) + (f - 1)];
      const double p = t["p_holm"].is_number() ? t["p_holm"].get<double>() : std::nan("");
      char b[64];
      if (p < 1e-300)  // the normal approximation's tail underflowed: print a bound, not 0
        std::snprintf(b, sizeof b, "%+.3f, p < 1e-300", num(t, "median_diff"));
      else
        std::snprintf(b, sizeof b, "%+.3f, p %.1e", num(t, "median_diff"), p);
      md += std::string(" ") + b + " |";
    }
    md += "\n";
  }
  if (summary["target"].is_object()) {
    const json& t = summary["target"];
    md += "\nBest filter on the average: " + t["best"].get<std::string>() + ", ADE " +
          fixed(num(t, "ade_ratio_to_baseline"), 3) + " x the baseline's, better on " +
          std::to_string(t["scenes_better"].get<int>()) + " of " + std::to_string(t["scenes"].get<int>()) +
          " scenes.\n";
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
