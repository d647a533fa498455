// Parameter declarations and their validation (docs/experiments.md: every parameter with its range).
//
// Each plugin declares its parameters once, as a list of ParamSpec: name,
// type, default, allowed range, one line of documentation. From that one
// declaration come JSON parsing and validation (resolve()), `foresight list`,
// the experiment-file reference in docs/experiments.md, sweeps, and the fully
// resolved configuration stored with the results.
//
// resolve() is strict: an unknown key is an error that names the nearest
// known key; a wrong type or an out-of-range value names the JSON pointer and
// what was expected. Nested plugins (ParamType::plugin) are objects with a
// "type" member selecting an entry of another registry, resolved recursively.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/grid.hpp"

namespace foresight {

using json = nlohmann::json;

enum class ParamType { boolean, integer, number, string, choice, cell, plugin, path };

/// Human name of a type, as printed by `foresight list` and in errors.
const char* type_name(ParamType t);

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::number;
  json default_value;  // null for a cell means "computed by the plugin" (documented in doc)
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;  // for ParamType::choice
  std::string kind;                  // registry kind, for ParamType::plugin
  std::string doc;

  /// "[0, 1]", "one of a|b", "registered world" ...: the allowed values, for docs and errors.
  std::string range_text() const;
};

using ParamSpecs = std::vector<ParamSpec>;

/// Builders for declarations, e.g. `param::integer("width", 100, 2, 65536, "grid width, cells")`.
namespace param {
ParamSpec boolean(std::string name, bool def, std::string doc);
ParamSpec integer(std::string name, long long def, double min, double max, std::string doc);
ParamSpec number(std::string name, double def, double min, double max, std::string doc);
ParamSpec string(std::string name, std::string def, std::string doc);
ParamSpec choice(std::string name, std::string def, std::vector<std::string> choices,
                 std::string doc);
/// A cell [x, y]; `null` default lets the plugin compute it.
ParamSpec cell(std::string name, std::string doc);
/// A file path. A relative path given in an experiment file is resolved
/// against that file's directory (the Location's file), so the resolved value
/// names the same file from the working directory; "" stays "".
ParamSpec path(std::string name, std::string def, std::string doc);
/// A nested plugin of registry `kind`, e.g. {"type": "axis_bounce", "count": 20}.
ParamSpec plugin(std::string name, std::string kind, std::string default_type, std::string doc);
}  // namespace param

/// What a registry tells the validator about one plugin.
struct Location;

/// A cross-field check run after the parameters resolved (for example
/// speed_min <= speed_max); it throws InputError through input_error().
using ParamCheck = std::function<void(const json& resolved, const Location& at)>;

struct PluginInfo {
  std::string name;
  std::string doc;
  ParamSpecs params;
  ParamCheck check;  // may be empty
};

/// A registry seen without its factory type: enough to validate and document.
class PluginTable {
 public:
  virtual ~PluginTable() = default;
  virtual const std::string& kind() const = 0;
  virtual const PluginInfo* find(std::string_view name) const = 0;
  virtual std::vector<const PluginInfo*> plugins() const = 0;
};

/// Finds the table of a registry kind ("world", "estimator" ...), or nullptr.
using TableLookup = std::function<const PluginTable*(std::string_view kind)>;

/// A lookup over `tables`, matching each table's kind(). The tables must
/// outlive the lookup.
TableLookup lookup_in(std::vector<const PluginTable*> tables);

/// Where a value came from, for error messages: the file and the JSON pointer.
struct Location {
  std::string file;
  std::string pointer;
  Location child(std::string_view key) const;
  Location child(size_t index) const;
  std::string text() const;
};

/// Throws InputError at `at` with `what`.
[[noreturn]] void input_error(const Location& at, const std::string& what);

/// Checks `given` against `specs` and returns an object holding every
/// declared parameter (given or default). Throws InputError.
json resolve_params(const ParamSpecs& specs, const json& given, const Location& at,
                    const TableLookup& tables);

/// Resolves a plugin object {"type": NAME, ...params} (or the string NAME)
/// against the table of `kind`. The result always carries "type".
json resolve_plugin(std::string_view kind, const json& given, const Location& at,
                    const TableLookup& tables, std::string_view default_type = {});

/// The nearest of `candidates` to `word` (Levenshtein), or "" when none is close.
std::string nearest(std::string_view word, const std::vector<std::string>& candidates);

/// Typed read access to a resolved parameter object.
class Params {
 public:
  explicit Params(json resolved) : j_(std::move(resolved)) {}
  bool boolean(const std::string& name) const { return j_.at(name).get<bool>(); }
  long long integer(const std::string& name) const { return j_.at(name).get<long long>(); }
  double number(const std::string& name) const { return j_.at(name).get<double>(); }
  std::string string(const std::string& name) const { return j_.at(name).get<std::string>(); }
  bool has_cell(const std::string& name) const { return !j_.at(name).is_null(); }
  Cell cell(const std::string& name) const {
    const json& c = j_.at(name);
    return {c.at(0).get<int>(), c.at(1).get<int>()};
  }
  const json& at(const std::string& name) const { return j_.at(name); }
  const json& raw() const { return j_; }

 private:
  json j_;
};

}  // namespace foresight
