// One plugin under a contract suite: its test name and a maker of fresh
// instances. The contract headers (testing/*_contract.hpp) take these as
// their test parameter; testing/plugins.hpp and the in-tree tests build them
// from a registry.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "core/params.hpp"
#include "core/registry.hpp"

namespace foresight::testing {

/// A plugin of base class T: `name` is a test name (letters, digits, '_'),
/// `make` builds a fresh instance with the parameters the case was made with.
template <class T>
struct PluginCase {
  std::string name;
  std::function<std::unique_ptr<T>()> make;
  static std::string name_of(const ::testing::TestParamInfo<PluginCase>& info) { return info.param.name; }
  friend void PrintTo(const PluginCase& c, std::ostream* os) { *os << c.name; }
};

/// The cases of `names` in `registry` (each a plugin name with its defaults,
/// or a {"type": ..., params} object under the name `label`), resolved
/// through `lookup` as an experiment file is; `registry` must outlive them.
template <class T>
std::vector<PluginCase<T>> registry_cases(const Registry<T>& registry, TableLookup lookup,
                                          const std::vector<std::pair<std::string, json>>& cases) {
  std::vector<PluginCase<T>> out;
  for (const auto& [label, given] : cases) {
    const json resolved = resolve_plugin(registry.kind(), given, Location{"test", ""}, lookup);
    out.push_back({label, [&registry, resolved] { return registry.make(resolved); }});
  }
  return out;
}

/// Every plugin of `registry` with its defaults, except those in `given`,
/// which are made from their own JSON (for plugins whose defaults cannot run
/// alone, such as a world that needs a map file).
template <class T>
std::vector<PluginCase<T>> every_plugin(const Registry<T>& registry, TableLookup lookup,
                                        const std::vector<std::pair<std::string, json>>& given = {}) {
  std::vector<std::pair<std::string, json>> cases;
  for (const PluginInfo* p : registry.plugins()) {
    json j = p->name;
    for (const auto& [label, g] : given)
      if (label == p->name) j = g;
    cases.emplace_back(p->name, j);
  }
  return registry_cases(registry, std::move(lookup), cases);
}

}  // namespace foresight::testing
