// Filters on real pedestrian tracks (`"kind": "pedestrians"`): the ETH/UCY
// benchmark protocol (Social-GAN, A. Gupta et al., CVPR 2018): every window
// of observed + predicted consecutive positions of one pedestrian (8 + 12 by
// default, one step = one row step of the file, stride 1), the filter runs
// over the observed positions and predicts the rest;
//   ADE = mean over the predicted steps of |prediction - truth| (metres),
//   FDE = |prediction - truth| at the last step.
// Any registered estimator that takes positions runs, one track per window
// (estimators::make_track; motion cv unless given, where it has a motion).
// Beside every filter, the constant-velocity baseline that uses only the
// last two observed positions: p_{n+k} = p_n + k (p_n - p_{n-1}).
// Scene files are `frame id x y` (tabs or spaces); a track is the rows of
// one id whose frames follow each other by `frame_step`; a larger gap starts
// a new track (worlds::read_pedestrian_recording). A scene may have several
// files (univ = students001 + students003): its windows are theirs together.
// With "tune" (e.g. {"q": [...], "r": [...]}), every filter runs over the
// grid of those keys, and the parameters scored on a scene are the grid
// point with the lowest mean ADE over the averaged scenes of the other
// groups (leave one scene out: the test scene is never tuned on).
// Summary: per scene and method ADE/FDE, the chosen parameters, the average
// over the averaged scenes, and paired Wilcoxon tests of every filter
// against the baseline on the per-window ADE (Holm over every test).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/params.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/run/run.hpp"
#include "experiments/rows.hpp"

namespace foresight::experiments {

struct PedestrianScene {
  std::string label;
  std::vector<std::string> files;  // resolved against the experiment file's folder
  double dt = 0.4;                 // seconds per row step
  int frame_step = 10;
  std::string group;               // leave-one-out unit (default: the label)
  bool average = true;             // counted in the scene average
};

struct PedestrianSpec {
  std::string file, name, description;
  int observed = 8, predicted = 12, stride = 1;
  std::uint64_t seed = 1;
  std::vector<PedestrianScene> scenes;
  std::vector<std::string> filters;  // labels; the baseline is not among them
  std::vector<json> estimators;      // resolved, cv and position unless given
  // Leave-one-scene-out tuning (the "tune" object: key -> list of values):
  // per filter and scene group G, the grid point with the lowest mean ADE
  // over the averaged scenes outside G is the one scored on G's scenes.
  std::vector<std::string> tune_keys;
  std::vector<std::vector<json>> grid;  // per filter: resolved estimators, one per grid point
  json source;
  const Registry<estimators::Estimator>* registry = nullptr;  // builds them, one per window
};

bool is_pedestrians(const json& doc);

/// Parses a pedestrians experiment and reads every scene file (errors at FILE:LINE).
PedestrianSpec load_pedestrians(const std::string& file, const json& doc, const Plugins& plugins);

/// Scores the baseline and every filter on every scene on `jobs` threads;
/// rows go to `db` (created) when it is non-empty.
std::vector<PedestrianScore> run_pedestrians(const PedestrianSpec& spec, int jobs,
                                             const std::string& db, const std::string& command,
                                             const ProgressFn& progress);

json summarize_pedestrians(const PedestrianSpec& spec, const std::vector<PedestrianScore>& scores);
std::string pedestrians_markdown(const PedestrianSpec& spec, const json& summary);

}  // namespace foresight::experiments
