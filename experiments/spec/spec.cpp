#include "experiments/spec/spec.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "core/escape.hpp"
#include "core/input.hpp"
#include "core/random.hpp"

namespace foresight::experiments {

namespace {

// Keys handled outside experiment_params(): sections with their own rules.
// ("plugins": the plugin libraries, loaded by the command line before the file is read.)
const std::vector<std::string> kSectionKeys = {"episode", "methods",  "variants", "zip",
                                               "sweep",   "tables",   "profiles", "plugins"};

// Top-level keys a configuration cannot change (they are the experiment's).
const std::vector<std::string> kFixedKeys = {"name", "description", "seed",   "trials",   "variants",
                                              "zip",  "sweep",       "tables", "profiles", "plugins"};

std::string dump_short(const json& v) {
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

}  // namespace

ParamSpecs experiment_params() {
  return {
      param::string("name", "", "experiment name, stored with the results"),
      param::string("description", "", "free text"),
      param::integer("seed", 1, 0, 9007199254740991.0,
                     "experiment seed; every random stream derives from it"),
      param::integer("trials", 100, 1, 1e7, "trials per configuration (each runs every method)"),
      param::plugin("world", "world", "random_grid", "the world generator"),
      param::plugin("sensor", "sensor", "gaussian_position", "the obstacle sensor"),
  };
}

ParamSpecs episode_params() {
  return {
      param::integer("max_ticks", 0, 0, 1e9, "ticks before a timeout failure; 0 = 4 (W + H)"),
      param::integer("max_no_path_ticks", 10, 0, 1e9,
                     "consecutive ticks without a path before a no_path failure"),
      param::integer("expansion_limit", 0, 0, 1e15, "planner expansions per call; 0 = none"),
      param::number("time_limit_ms", 0.0, 0.0, 1e9, "planner wall-clock per call; 0 = none"),
      param::choice("on_no_path", "least_risk", {"stay", "least_risk", "retreat"},
                    "a tick without a plan: stay (the robot freezes: the paper's reading), least_risk "
                    "(the wait or move of least risk at the next tick, swaps counted, never a static cell) or "
                    "retreat (back along its trail to the latest cell predicted free, else least_risk)"),
      param::choice("on_collision", "fail", {"fail", "continue"},
                    "fail: a collision ends the trial; continue: collisions are counted (`collisions`) "
                    "and the trial fails only by no_path or timeout"),
      param::integer("warmup_ticks", 0, 0, 1e6,
                     "ticks the robot first spends observing (no planning, moving only as on_no_path "
                     "says), counted in its ticks"),
  };
}

ParamSpecs method_params() {
  return {
      param::string("label", "", "the method's name in tables (required, unique)"),
      param::plugin("estimator", "estimator", "last_observation", "obstacle filter bank"),
      param::plugin("risk", "risk", "snapshot", "how the forecast blocks cells"),
      param::plugin("planner", "planner", "astar", "the path planner"),
      param::plugin("replan", "replan", "every_tick", "when to plan again"),
  };
}

ParamSpecs profile_params() {
  return {
      param::string("description", "", "what the profile is for"),
      param::integer("trials", 0, 0, 1e7, "trials per configuration; 0 = as in the file"),
  };
}

const std::vector<std::string>& table_metrics() {
  static const std::vector<std::string> m = {
      "failure_rate",          "path_length_mean",        "planning_time_ms_mean",
      "planning_time_ms_median", "planning_time_ms_total_mean", "plans_mean",
      "expansions_mean",       "tracking_rmse_mean",      "ticks_mean"};
  return m;
}

json read_json_file(const std::string& file) {
  // A regular file of at most 16 MiB, nested at most 64 deep, no key twice (core/input.hpp).
  return parse_json_strict(read_input_file(file, kMaxJsonFileBytes), file);
}

namespace {

// Sets doc[ptr] = value. A plugin named by its string shorthand on the way
// ("estimator": "ukf") is first expanded to {"type": "ukf"}, so that
// /methods/0/estimator/q can be set or swept.
void set_pointer(json& doc, const std::string& ptr, const json& value) {
  const json::json_pointer p(ptr);
  json::json_pointer parent = p.parent_pointer();
  std::vector<json::json_pointer> chain;
  for (json::json_pointer q = parent; !q.empty(); q = q.parent_pointer()) chain.push_back(q);
  for (auto it = chain.rbegin(); it != chain.rend(); ++it)
    if (doc.contains(*it) && doc[*it].is_string()) doc[*it] = json{{"type", doc[*it]}};
  // An array index may name an element or the end ("-" or the size), never
  // beyond: nlohmann would fill the gap with nulls (/methods/100000000 took 6.5 GB).
  std::vector<std::string> tokens;
  for (json::json_pointer q = p; !q.empty(); q = q.parent_pointer()) tokens.insert(tokens.begin(), q.back());
  json::json_pointer at;
  for (const std::string& token : tokens) {
    if (doc.contains(at) && doc[at].is_array() && token != "-") {
      const size_t size = doc[at].size();
      if (token.empty() || token.size() > 9 || token.find_first_not_of("0123456789") != std::string::npos ||
          std::stoul(token) > size)
        throw json::out_of_range::create(401, "index " + token + " is beyond the end of " +
                                                  (at.empty() ? std::string("/") : at.to_string()) + " (" +
                                                  std::to_string(size) + " entries)", static_cast<const json*>(nullptr));
    }
    at /= token;
  }
  doc[p] = value;
}

std::string last_token(const std::string& ptr) {
  auto p = ptr.rfind('/');
  return p == std::string::npos ? ptr : ptr.substr(p + 1);
}

std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

// A label must be printable (no control character: a NUL cut "A\u0000x" to "A"
// in the database) and valid UTF-8, and differ from `others` once white space is collapsed.
void check_label(const std::string& label, const std::vector<std::string>& others, const Location& at) {
  const std::string shown = json(label).dump(-1, ' ', false, json::error_handler_t::replace);
  if (const std::string why = label_problem(label); !why.empty()) input_error(at, "the label " + shown + " " + why);
  for (const auto& o : others)
    if (normalised_label(o) == normalised_label(label))
      input_error(at, o == label ? "label " + shown + " is used twice"
                                 : "label " + shown + " is the same as " +
                                       json(o).dump(-1, ' ', false, json::error_handler_t::replace) +
                                       " once white space is collapsed");
}

// One axis of the expansion: a list of (pointer -> value) assignments with labels.
struct Axis {
  std::vector<json> assignments;  // each an object pointer -> value
  std::vector<std::string> labels;
};

// The first token of a JSON pointer ("/world/width" -> "world").
std::string first_token(const std::string& ptr) {
  const auto p = ptr.find('/', 1);
  std::string t = ptr.substr(1, p == std::string::npos ? std::string::npos : p - 1), out;
  for (size_t i = 0; i < t.size(); ++i) {  // unescape ~1 and ~0 (RFC 6901)
    if (t[i] == '~' && i + 1 < t.size() && (t[i + 1] == '0' || t[i + 1] == '1')) {
      out += t[i + 1] == '1' ? '/' : '~';
      ++i;
    } else {
      out += t[i];
    }
  }
  return out;
}

// A configuration axis cannot change what belongs to the whole experiment.
void check_not_fixed(const std::string& ptr, const Location& at, const char* axis) {
  if (std::find(kFixedKeys.begin(), kFixedKeys.end(), first_token(ptr)) != kFixedKeys.end())
    input_error(at, "'" + first_token(ptr) + "' belongs to the experiment; " + axis + " cannot change it");
}

Axis zip_axis(const json& zip, const Location& at) {
  Axis axis;
  if (!zip.is_object() || zip.empty())
    input_error(at, "expected an object of /json/pointer: [values...]");
  size_t n = 0;
  bool first = true;
  for (auto it = zip.begin(); it != zip.end(); ++it) {
    const Location here = at.child(it.key());
    if (it.key() != "label" && (it.key().empty() || it.key()[0] != '/'))
      input_error(here, "a zip key is a JSON pointer (\"/world/width\") or \"label\"");
    if (it.key() != "label") check_not_fixed(it.key(), here, "a zip");
    if (!it->is_array() || it->empty()) input_error(here, "expected a non-empty list of values");
    if (first) n = it->size(), first = false;
    if (it->size() != n)
      input_error(here, "has " + std::to_string(it->size()) + " values, the other zip lists " +
                            std::to_string(n));
  }
  for (size_t i = 0; i < n; ++i) {
    json a = json::object();
    std::string label, auto_label;
    for (auto it = zip.begin(); it != zip.end(); ++it) {
      if (it.key() == "label") {
        if (!(*it)[i].is_string()) input_error(at.child("label").child(i), "expected a string");
        label = (*it)[i].get<std::string>();
        if (!label.empty()) check_label(label, axis.labels, at.child("label").child(i));
        continue;
      }
      a[it.key()] = (*it)[i];
      auto_label += (auto_label.empty() ? "" : ", ") + last_token(it.key()) + "=" + value_text((*it)[i]);
    }
    axis.assignments.push_back(a);
    axis.labels.push_back(label.empty() ? auto_label : label);
  }
  return axis;
}

std::vector<Axis> sweep_axes(const json& sweep, const Location& at) {
  std::vector<Axis> axes;
  if (!sweep.is_object() || sweep.empty())
    input_error(at, "expected an object of /json/pointer: [values...]");
  for (auto it = sweep.begin(); it != sweep.end(); ++it) {
    const Location here = at.child(it.key());
    if (it.key().empty() || it.key()[0] != '/')
      input_error(here, "a sweep key is a JSON pointer such as \"/world/dynamic_obstacles/count\"");
    check_not_fixed(it.key(), here, "a sweep");
    if (!it->is_array() || it->empty()) input_error(here, "expected a non-empty list of values");
    Axis axis;
    for (const auto& v : *it) {
      axis.assignments.push_back(json{{it.key(), v}});
      axis.labels.push_back(last_token(it.key()) + "=" + value_text(v));
    }
    axes.push_back(std::move(axis));
  }
  return axes;
}

// True when `a` is `b` or one of its ancestors (token-wise).
bool is_prefix(const std::string& a, const std::string& b) {
  return b.compare(0, a.size(), a) == 0 && (b.size() == a.size() || b[a.size()] == '/');
}

// The `variants` axis: a list of {"label": ..., "set": {pointer: value}}.
Axis variants_axis(const json& variants, const Location& at) {
  Axis axis;
  if (!variants.is_array() || variants.empty())
    input_error(at, "expected a non-empty list of {\"label\": ..., \"set\": {\"/json/pointer\": value}}");
  for (size_t v = 0; v < variants.size(); ++v) {
    const Location here = at.child(v);
    const json& e = variants[v];
    if (!e.is_object()) input_error(here, "expected an object {\"label\": ..., \"set\": {...}}");
    for (auto it = e.begin(); it != e.end(); ++it)
      if (it.key() != "label" && it.key() != "set") {
        const std::string hint = nearest(it.key(), {"label", "set"});
        input_error(here.child(it.key()), "unknown key '" + it.key() + "'" +
                                              (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
      }
    if (!e.contains("label")) input_error(here, "a variant needs a \"label\"");
    if (!e["label"].is_string() || e["label"].get<std::string>().empty())
      input_error(here.child("label"), "expected a non-empty string");
    const std::string label = e["label"].get<std::string>();
    check_label(label, axis.labels, here.child("label"));
    const json set = e.value("set", json::object());
    if (!set.is_object()) input_error(here.child("set"), "expected an object of /json/pointer: value");
    for (auto it = set.begin(); it != set.end(); ++it) {
      const Location loc = here.child("set").child(it.key());
      if (it.key().empty() || it.key()[0] != '/')
        input_error(loc, "a variant key is a JSON pointer such as \"/methods/1/risk/horizon\"");
      try {
        (void)json::json_pointer(it.key());
      } catch (const json::exception&) {
        input_error(loc, "not a JSON pointer");
      }
      check_not_fixed(it.key(), loc, "a variant");
    }
    axis.assignments.push_back(set);
    axis.labels.push_back(label);
  }
  return axis;
}

// Checks that `ptr` names a place in `doc` a value can be set at: every
// list on the way is indexed within its length, and no token goes inside a
// number, string or boolean (string plugin shorthands count as objects).
void check_target(const json& doc, const std::string& ptr, const Location& at) {
  const json* node = &doc;
  std::string walked;
  const json::json_pointer p(ptr);
  std::vector<std::string> tokens;
  for (json::json_pointer q = p; !q.empty(); q = q.parent_pointer()) tokens.push_back(q.back());
  std::reverse(tokens.begin(), tokens.end());
  for (size_t i = 0; i < tokens.size(); ++i) {
    const std::string& t = tokens[i];
    if (node->is_array()) {
      const bool digits = !t.empty() && t.size() < 10 &&
                          std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
      if (!digits || std::stoul(t) >= node->size())
        input_error(at, "no such target: " + (walked.empty() ? std::string("/") : walked) + " is a list of " +
                            std::to_string(node->size()) + ", there is no element '" + t + "'");
      node = &(*node)[std::stoul(t)];
    } else if (node->is_object()) {
      if (!node->contains(t)) return;  // a new key: the resolution checks it is declared
      node = &(*node)[t];
    } else if (node->is_string() && i > 0) {
      return;  // a plugin's string shorthand: expanded to {"type": ...} when set
    } else {
      input_error(at, "no such target: " + walked + " is " + std::string(node->type_name()) +
                          ", not an object or a list");
    }
    walked += "/" + t;
  }
}

}  // namespace

void apply_profile(json& doc, const std::string& file, const std::string& name) {
  const Location root{file, ""};
  if (!doc.is_object() || !doc.contains("profiles")) {
    if (!name.empty()) input_error(root.child("profiles"), "no profile '" + name + "': the file declares no profiles");
    return;
  }
  const Location pl = root.child("profiles");
  const json& ps = doc["profiles"];
  if (!ps.is_object()) input_error(pl, "expected an object {name: {trials, set}}");
  json chosen;
  std::vector<std::string> names;
  for (auto it = ps.begin(); it != ps.end(); ++it) {
    const Location here = pl.child(it.key());
    names.push_back(it.key());
    if (!it->is_object()) input_error(here, "expected an object {description, trials, set}");
    json given = *it;
    json set = given.contains("set") ? given["set"] : json::object();
    given.erase("set");
    const json r = resolve_params(profile_params(), given, here, {});
    if (!set.is_object()) input_error(here.child("set"), "expected an object of /json/pointer: value");
    for (auto s = set.begin(); s != set.end(); ++s)
      if (s.key().empty() || s.key()[0] != '/')
        input_error(here.child("set").child(s.key()),
                    "a profile's set key is a JSON pointer such as \"/world/width\"");
    if (it.key() == name) chosen = json{{"trials", r["trials"]}, {"set", set}, {"at", here.pointer}};
  }
  if (name.empty()) return;
  if (chosen.is_null()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    const std::string hint = nearest(name, names);
    input_error(pl, "no profile '" + name + "'" + (hint.empty() ? "" : " (did you mean '" + hint + "'?)") +
                        "; declared: " + list);
  }
  const Location here{file, chosen["at"].get<std::string>()};
  for (auto s = chosen["set"].begin(); s != chosen["set"].end(); ++s) {
    try {
      set_pointer(doc, s.key(), s.value());
    } catch (const json::exception& e) {
      input_error(here.child("set").child(s.key()), std::string("cannot set this pointer: ") + e.what());
    }
  }
  if (chosen["trials"].get<long long>() > 0) doc["trials"] = chosen["trials"];
}

void apply_set(json& doc, const std::string& set) {
  const auto eq = set.find('=');
  if (set.empty() || set[0] != '/' || eq == std::string::npos)
    throw InputError("--set " + set, "expected /json/pointer=value");
  const std::string ptr = set.substr(0, eq), text = set.substr(eq + 1);
  const std::string shown = "--set " + excerpt(set, 80);
  if (set.size() > kMaxSetBytes)
    throw InputError(shown, "longer than " + std::to_string(kMaxSetBytes) + " bytes");
  if (valid_utf8(text) != text) throw InputError(shown, "the value is not valid UTF-8");
  json value;
  try {
    value = parse_json_strict(text, "value");
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (what.find("malformed JSON: syntax error") == std::string::npos)  // 1e400, too deep, a key twice
      throw InputError(shown, what.find("number overflow") != std::string::npos
                                  ? std::string("the number is out of range (number overflow)")
                                  : what);
    value = text;  // a bare word is a string
  }
  try {
    set_pointer(doc, ptr, value);
  } catch (const json::exception& e) {
    std::string what = e.what();
    if (auto q = what.find("] "); q != std::string::npos) what = what.substr(q + 2);
    throw InputError(shown, "cannot set " + excerpt(ptr, 80) + ": " + what);
  }
}

ExperimentSpec load_experiment(const std::string& file, const Overrides& ov,
                               const Plugins& plugins) {
  return load_experiment(file, read_json_file(file), ov, plugins);
}

std::vector<std::string> find_problems(const std::string& file, const Overrides& ov,
                                       const Plugins& plugins) {
  std::vector<std::string> problems;
  json doc;
  try {
    doc = read_json_file(file);
  } catch (const InputError& e) {
    return {e.what()};
  }
  for (int round = 0; round < 100; ++round) {
    try {
      const ExperimentSpec spec = load_experiment(file, doc, ov, plugins);
      check_runnable(spec, plugins);
      return problems;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      if (std::find(problems.begin(), problems.end(), msg) != problems.end()) return problems;
      problems.push_back(msg);
      // Drop the offending value and look further.
      const std::string& ptr = e.pointer();
      if (ptr.empty() || ptr == "/" || !doc.is_object()) return problems;
      try {
        json::json_pointer p(ptr);
        if (!doc.contains(p)) {
          // Inside a string shorthand or a swept value: drop the nearest existing parent.
          while (!p.empty() && !doc.contains(p)) p = p.parent_pointer();
          if (p.empty()) return problems;
        }
        const json::json_pointer parent = p.parent_pointer();
        json& container = parent.empty() ? doc : doc[parent];
        if (container.is_object()) container.erase(p.back());
        else if (container.is_array()) container.erase(static_cast<size_t>(std::stoul(p.back())));
        else return problems;
      } catch (const std::exception&) {
        return problems;
      }
    }
  }
  return problems;
}

namespace {

// The steps of load_experiment, in the order it takes them.

/// "unknown key 'x' (did you mean 'y'?)" for a top-level key not in `keys`.
std::string unknown_key_message(const std::string& key, const std::vector<std::string>& keys) {
  const std::string hint = nearest(key, keys);
  return "unknown key '" + key + "'" + (hint.empty() ? "" : " (did you mean '" + hint + "'?)");
}

/// The expansion's axes: variants (one axis) x zip (one axis) x sweep (one
/// axis per pointer), at most kMaxConfigurations configurations.
std::vector<Axis> expansion_axes(const json& doc, const Location& root) {
  std::vector<Axis> axes;
  if (doc.contains("variants")) axes.push_back(variants_axis(doc["variants"], root.child("variants")));
  if (doc.contains("zip")) axes.push_back(zip_axis(doc["zip"], root.child("zip")));
  if (doc.contains("sweep")) {
    auto s = sweep_axes(doc["sweep"], root.child("sweep"));
    axes.insert(axes.end(), s.begin(), s.end());
  }
  long long products = 1;
  for (const auto& a : axes)
    if ((products *= static_cast<long long>(a.assignments.size())) > kMaxConfigurations)
      input_error(root.child(doc.contains("sweep") ? "sweep" : "zip"),
                  "more than " + std::to_string(kMaxConfigurations) +
                      " configurations (the product of the sweep's lists)");
  return axes;
}

/// The episode section, resolved; max_ticks 0 becomes 4 (W + H), or 1000
/// for a world without a width. `ep` keeps the resolved object.
EpisodeSpec resolve_episode(const json& cdoc, const json& world, const Location& root, const TableLookup& tables,
                            json& ep) {
  ep = resolve_params(episode_params(), cdoc.value("episode", json::object()), root.child("episode"), tables);
  EpisodeSpec e;
  e.max_ticks = ep["max_ticks"].get<int>();
  e.max_no_path_ticks = ep["max_no_path_ticks"].get<int>();
  e.expansion_limit = ep["expansion_limit"].get<long long>();
  e.time_limit_ms = ep["time_limit_ms"].get<double>();
  e.on_no_path = ep["on_no_path"].get<std::string>();
  e.continue_after_collision = ep["on_collision"].get<std::string>() == "continue";
  e.warmup_ticks = ep["warmup_ticks"].get<int>();
  if (e.max_ticks == 0 && world.contains("width") && world.contains("height"))
    e.max_ticks = 4 * (world["width"].get<int>() + world["height"].get<int>());
  if (e.max_ticks == 0) e.max_ticks = 1000;
  ep["max_ticks"] = e.max_ticks;
  return e;
}

/// The methods, resolved into cfg.methods; returns their resolved objects.
json resolve_methods(const json& cdoc, const Location& root, const TableLookup& tables, ConfigSpec& cfg) {
  const Location mloc = root.child("methods");
  if (!cdoc.contains("methods")) input_error(root, "missing \"methods\": a list of methods");
  const json& methods = cdoc["methods"];
  if (!methods.is_array() || methods.empty()) input_error(mloc, "expected a non-empty list of methods");
  json rmethods = json::array();
  for (size_t m = 0; m < methods.size(); ++m) {
    json rm = resolve_params(method_params(), methods[m], mloc.child(m), tables);
    MethodSpec ms;
    ms.label = rm["label"].get<std::string>();
    if (ms.label.empty()) input_error(mloc.child(m), "a method needs a \"label\"");
    std::vector<std::string> earlier;
    for (const auto& other : cfg.methods) earlier.push_back(other.label);
    check_label(ms.label, earlier, mloc.child(m).child("label"));
    ms.estimator = rm["estimator"];
    ms.risk = rm["risk"];
    ms.planner = rm["planner"];
    ms.replan = rm["replan"];
    cfg.methods.push_back(ms);
    rmethods.push_back(rm);
  }
  return rmethods;
}

/// An InputError raised while resolving a configuration, moved to where the
/// variant that brought the bad value writes it (when one did); rethrows.
[[noreturn]] void rethrow_at_variant(const InputError& e, const std::string& file,
                                     const std::vector<std::pair<std::string, Location>>& from_variant) {
  const std::string& at = e.pointer();
  const std::string what = std::string(e.what()).substr(std::min(std::strlen(e.what()), e.where().size() + 2));
  for (const auto& [ptr, vloc] : from_variant) {
    if (!at.empty() && is_prefix(ptr, at))  // inside the value the variant sets
      throw InputError(at_pointer(file, vloc.pointer + at.substr(ptr.size())), what,
                       vloc.pointer + at.substr(ptr.size()));
    if (!at.empty() && is_prefix(at, ptr))  // the plugin the variant's value is part of
      input_error(vloc, what);
  }
  throw e;
}

/// The file's "tables": titles, metrics, configuration labels, the paper's values.
std::vector<TableSpec> parse_tables(const json& doc, const Location& root, const ExperimentSpec& spec) {
  std::vector<TableSpec> out;
  if (!doc.contains("tables")) return out;
  const Location tl = root.child("tables");
  const json& ts = doc["tables"];
  if (!ts.is_array()) input_error(tl, "expected a list of tables");
  for (size_t t = 0; t < ts.size(); ++t) {
    const Location here = tl.child(t);
    const json& tj = ts[t];
    if (!tj.is_object()) input_error(here, "expected an object {title, metric, configs, paper}");
    for (auto it = tj.begin(); it != tj.end(); ++it)
      if (it.key() != "title" && it.key() != "metric" && it.key() != "configs" && it.key() != "paper")
        input_error(here.child(it.key()), unknown_key_message(it.key(), {"title", "metric", "configs", "paper"}));
    TableSpec tab;
    tab.title = tj.value("title", "");
    if (!tj.contains("metric") || !tj["metric"].is_string())
      input_error(here.child("metric"), "expected one of the summary metrics");
    tab.metric = tj["metric"].get<std::string>();
    const auto& ms = table_metrics();
    if (std::find(ms.begin(), ms.end(), tab.metric) == ms.end()) {
      std::string names;
      for (const auto& m : ms) names += (names.empty() ? "" : ", ") + m;
      input_error(here.child("metric"), "unknown metric '" + tab.metric + "'; known: " + names);
    }
    const json cfgs = tj.value("configs", json::array());
    if (!cfgs.is_array()) input_error(here.child("configs"), "expected a list of configuration labels");
    for (size_t c = 0; c < cfgs.size(); ++c) {
      int found = -1;
      if (cfgs[c].is_string())
        for (const auto& cfg : spec.configs)
          if (cfg.label == cfgs[c].get<std::string>()) found = cfg.index;
      if (found < 0)
        input_error(here.child("configs").child(c), "no configuration is labelled " + dump_short(cfgs[c]));
      tab.configs.push_back(found);
    }
    if (tab.configs.empty())
      for (const auto& cfg : spec.configs) tab.configs.push_back(cfg.index);
    if (tj.contains("paper")) {
      const json& p = tj["paper"];
      if (!p.is_object()) input_error(here.child("paper"), "expected {method label: [values]}");
      for (auto it = p.begin(); it != p.end(); ++it) {
        if (std::find(spec.methods.begin(), spec.methods.end(), it.key()) == spec.methods.end())
          input_error(here.child("paper").child(it.key()), "no method is labelled \"" + it.key() + "\"");
        if (!it->is_array() || it->size() != tab.configs.size())
          input_error(here.child("paper").child(it.key()),
                      "expected " + std::to_string(tab.configs.size()) + " values (one per configuration)");
      }
      tab.paper = p;
    }
    out.push_back(std::move(tab));
  }
  return out;
}

/// config_digest(seed, trials, configurations) with map paths as written in
/// the file (relative to it), so that shards run from other directories or
/// checkouts merge; built as text to hold no second copy of every
/// configuration (nlohmann's dump: sorted keys, no spaces).
std::string experiment_digest(const std::string& digest_configs, std::uint64_t seed, int trials) {
  const std::string text = "{\"configs\":[" + digest_configs + "],\"seed\":" + json(seed).dump() +
                           ",\"trials\":" + json(trials).dump() + "}";
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash_name(text)));
  return hex;
}

/// The file's name without folder and extension.
std::string default_name(const std::string& file) {
  auto slash = file.find_last_of('/');
  std::string base_name = slash == std::string::npos ? file : file.substr(slash + 1);
  if (auto dot = base_name.rfind('.'); dot != std::string::npos) base_name.resize(dot);
  return base_name;
}

}  // namespace

// Reads the document (profile, --set, --trials applied), checks its keys,
// expands its axes into configurations and resolves each (world, sensor,
// episode, methods; the stream keys and the digest from portable paths),
// checks the values every configuration overrides, then reads its tables.
ExperimentSpec load_experiment(const std::string& file, json doc, const Overrides& ov,
                               const Plugins& plugins) {
  ExperimentSpec spec;
  spec.file = file;
  const Location root{file, ""};
  if (!doc.is_object()) input_error(root, "an experiment file is a JSON object");
  apply_profile(doc, file, ov.profile);
  for (const auto& s : ov.sets) apply_set(doc, s);
  if (ov.trials > 0) doc["trials"] = ov.trials;
  spec.source = doc;

  const ParamSpecs top_specs = experiment_params();
  std::vector<std::string> top_keys;
  for (const auto& p : top_specs) top_keys.push_back(p.name);
  const size_t declared = top_keys.size();
  top_keys.insert(top_keys.end(), kSectionKeys.begin(), kSectionKeys.end());
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (std::find(top_keys.begin(), top_keys.end(), it.key()) == top_keys.end())
      input_error(root.child(it.key()), unknown_key_message(it.key(), top_keys));
  const TableLookup tables = plugins.lookup();

  const std::vector<Axis> axes = expansion_axes(doc, root);
  const bool has_variants = doc.contains("variants");
  const size_t zip_axis_index = has_variants ? 1 : 0;
  json base = doc;
  for (const char* k : {"variants", "zip", "sweep", "tables", "profiles"}) base.erase(k);

  const std::string portable_name = std::filesystem::path(file).filename().string();
  std::string digest_configs;  // the configurations with portable paths, for the digest
  std::vector<size_t> idx(axes.size(), 0);
  json first_doc;  // the first configuration's document, for the overridden values below
  for (int ci = 0;; ++ci) {
    ConfigSpec cfg;
    cfg.index = ci;
    json cdoc = base;
    std::string label;
    // The variant's pointers and where they are written, to report a bad value there.
    std::vector<std::pair<std::string, Location>> from_variant;
    for (size_t a = 0; a < axes.size(); ++a) {
      const json& asg = axes[a].assignments[idx[a]];
      const bool variant = has_variants && a == 0;
      for (auto it = asg.begin(); it != asg.end(); ++it) {
        const Location vloc = root.child("variants").child(idx[a]).child("set").child(it.key());
        if (variant) {
          check_target(cdoc, it.key(), vloc);
          from_variant.emplace_back(it.key(), vloc);
        }
        try {
          set_pointer(cdoc, it.key(), it.value());
        } catch (const json::exception& e) {
          input_error(variant ? vloc
                              : root.child(a == zip_axis_index && doc.contains("zip") ? "zip" : "sweep")
                                    .child(it.key()),
                      std::string("cannot apply this pointer: ") + e.what());
        }
        cfg.overrides[it.key()] = it.value();
      }
      if (variant) cfg.variant = axes[a].labels[idx[a]];
      label += (label.empty() ? "" : ", ") + axes[a].labels[idx[a]];
    }
    cfg.label = label.empty() ? "default" : label;
    // An axis may bring a key the file does not have: check the top level again.
    for (auto it = cdoc.begin(); it != cdoc.end(); ++it)
      if (std::find(top_keys.begin(), top_keys.end(), it.key()) == top_keys.end()) {
        const std::string what = unknown_key_message(it.key(), top_keys);
        for (const auto& [ptr, vloc] : from_variant)
          if (is_prefix("/" + it.key(), ptr)) input_error(vloc, what);
        input_error(root.child(it.key()), what);
      }
    try {
      // Resolve the configuration; errors name the pointer in the document.
      json top = json::object();
      for (size_t k = 0; k < declared; ++k)
        if (cdoc.contains(top_keys[k])) top[top_keys[k]] = cdoc[top_keys[k]];
      json r = resolve_params(top_specs, top, root, tables);
      cfg.world = r["world"];
      cfg.sensor = r["sensor"];
      json ep;
      cfg.episode = resolve_episode(cdoc, cfg.world, root, tables, ep);
      const json rmethods = resolve_methods(cdoc, root, tables, cfg);
      if (ci == 0) {
        spec.name = r["name"].get<std::string>();
        spec.description = r["description"].get<std::string>();
        spec.seed = r["seed"].get<std::uint64_t>();
        spec.trials = r["trials"].get<int>();
        for (const auto& m : cfg.methods) spec.methods.push_back(m.label);
      }
      cfg.resolved = {{"world", cfg.world}, {"sensor", cfg.sensor}, {"episode", ep}, {"methods", rmethods}};
      // The stream keys: world and sensor resolved again with paths relative
      // to the experiment file, as written, so that they do not depend on the
      // working directory.
      const json portable = resolve_params(top_specs, top, Location{portable_name, ""}, tables);
      cfg.world_key = hash_name(portable["world"].dump());
      cfg.stream_key = hash_name(json{{"world", portable["world"]}, {"sensor", portable["sensor"]}}.dump());
      json digest_cfg = cfg.resolved;
      digest_cfg["world"] = portable["world"];
      digest_cfg["sensor"] = portable["sensor"];
      digest_configs += (ci ? "," : "") + digest_cfg.dump();
    } catch (const InputError& e) {
      rethrow_at_variant(e, file, from_variant);
    }
    if (ci == 0) first_doc = cdoc;
    spec.configs.push_back(std::move(cfg));

    // Next index, last axis fastest; done when every axis wrapped.
    bool more = false;
    for (size_t a = axes.size(); a-- > 0;) {
      if (++idx[a] < axes[a].assignments.size()) {
        more = true;
        break;
      }
      idx[a] = 0;
    }
    if (!more) break;
  }
  // A value of the file that every configuration overrides is still checked
  // (type and range): the first configuration with the file's own values put
  // back for every pointer of one axis at a time (a zip's pointers together,
  // so that the file's own width goes back with its own obstacle count).
  for (const auto& a : axes) {
    std::set<std::string> overridden;
    for (const auto& asg : a.assignments)
      for (auto it = asg.begin(); it != asg.end(); ++it) overridden.insert(it.key());
    json probe = first_doc;
    bool any = false;
    for (const auto& ptr : overridden) {
      const json::json_pointer p(ptr);
      if (!base.contains(p)) continue;
      set_pointer(probe, ptr, base[p]);
      any = true;
    }
    if (any) (void)load_experiment(file, std::move(probe), Overrides{}, plugins);
  }
  if (spec.name.empty()) spec.name = default_name(file);
  spec.tables = parse_tables(doc, root, spec);
  spec.digest = experiment_digest(digest_configs, spec.seed, spec.trials);
  return spec;
}

std::string config_digest(std::uint64_t seed, int trials, const json& resolved_configs) {
  const std::string text = json{{"seed", seed}, {"trials", trials}, {"configs", resolved_configs}}.dump();
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash_name(text)));
  return hex;
}

std::string particle_budget_problem(long long particles, long long tracks, const char* what) {
  const double bytes = static_cast<double>(particles) * static_cast<double>(tracks) * kParticleBytes;
  if (bytes <= kFilterMemoryBudgetBytes) return "";
  char b[200];
  std::snprintf(b, sizeof b,
                "a particle filter of %lld particles x %lld %s needs about %.0f MB of filter state, "
                "more than the memory budget of %.0f MB",
                particles, tracks, what, bytes / (1 << 20), kFilterMemoryBudgetBytes / (1 << 20));
  return b;
}

void check_runnable(const ExperimentSpec& spec, const Plugins& plugins) {
  const Location root{spec.file, ""};
  for (const auto& cfg : spec.configs) {
    const std::string in_cfg = spec.configs.size() > 1 ? " (configuration '" + cfg.label + "')" : "";
    long long cells = 0, obstacles = 0;
    MeasurementKind sensor_kind = MeasurementKind::position;
    try {
      auto gen = plugins.worlds.make(cfg.world);
      Rng rng = make_rng(derive_seed(spec.seed, cfg.world_key, 0, "world"));
      const auto world = gen->generate(rng);
      cells = world.grid().size();
      obstacles = static_cast<long long>(world.obstacles().size());
      sensor_kind = plugins.sensors.make(cfg.sensor)->model(world.grid()).kind;
    } catch (const InputError& e) {
      input_error(root.child("world"), e.what() + in_cfg);
    }
    for (size_t m = 0; m < cfg.methods.size(); ++m) {
      const auto& ms = cfg.methods[m];
      const Location at = root.child("methods").child(m);
      auto risk = plugins.risks.make(ms.risk);
      // What one planning call holds (docs/reliability.md): a forecast of
      // obstacles x (H + 1) Gaussians (48 bytes each) and a risk map of
      // cells x layers bytes (H + 2 layers for a timed model, else 1).
      const long long h = risk->horizon(), layers = risk->timed() ? h + 2 : 1;
      if (obstacles * (h + 1) > kMaxForecastEntries)
        input_error(h > 0 ? at.child("risk").child("horizon") : root.child("world").child("dynamic_obstacles"),
                    "a forecast of " + std::to_string(obstacles) + " obstacles x " + std::to_string(h + 1) +
                        " ticks is too large: at most " + std::to_string(kMaxForecastEntries) +
                        " obstacle-ticks (fewer obstacles or a shorter horizon)" + in_cfg);
      if (cells * layers > kMaxRiskMapCells)
        input_error(at.child("risk").child("horizon"),
                    "a risk map of " + std::to_string(cells) + " cells x " + std::to_string(layers) +
                        " layers is too large: at most " + std::to_string(kMaxRiskMapCells) +
                        " (a smaller map or a shorter horizon)" + in_cfg);
      auto planner = plugins.planners.make(ms.planner);
      if (ms.estimator.is_object() && ms.estimator.value("type", "") == "pf" && ms.estimator.contains("particles"))
        if (const std::string why = particle_budget_problem(ms.estimator["particles"].get<long long>(), obstacles, "obstacles");
            !why.empty())
          input_error(at.child("estimator").child("particles"), why + in_cfg);
      auto estimator = plugins.estimators.make(ms.estimator);
      const auto caps = estimator->capabilities();
      const bool rb_sensor = sensor_kind == MeasurementKind::range_bearing;
      if (!rb_sensor && !caps.position_measurements)
        input_error(at.child("estimator").child("measurement"),
                    "the sensor measures positions; this estimator expects range and bearing "
                    "(the range_bearing sensor)" + in_cfg);
      if (rb_sensor && !caps.range_bearing_measurements)
        input_error(at.child("estimator").child("measurement"),
                    "the range_bearing sensor measures range and bearing; this estimator expects "
                    "positions (\"measurement\": \"range_bearing\")" + in_cfg);
      (void)plugins.policies.make(ms.replan);
      if (risk->timed() && !planner->capabilities().timed)
        input_error(at.child("planner"), "planner '" + ms.planner["type"].get<std::string>() +
                                             "' cannot use the timed risk model '" +
                                             ms.risk["type"].get<std::string>() + "'" + in_cfg);
      if (!risk->timed() && planner->capabilities().needs_timed)
        input_error(at.child("planner"), "planner '" + ms.planner["type"].get<std::string>() +
                                          "' needs a timed risk model, '" +
                                          ms.risk["type"].get<std::string>() + "' is not" + in_cfg);
    }
  }
}

}  // namespace foresight::experiments
