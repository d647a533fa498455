// The plugin registry: a table of names to factories, one per plugin kind.
//
// OMPL/MoveIt style: each folder fills its tables in one explicit
// registration function (no static-initialisation tricks that a static
// library could drop). A plugin declares its parameters once; make()
// receives them resolved and validated.
#pragma once

#include <algorithm>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/params.hpp"

namespace foresight {

template <class Base>
class Registry final : public PluginTable {
 public:
  using Factory = std::function<std::unique_ptr<Base>(const Params&)>;

  explicit Registry(std::string kind) : kind_(std::move(kind)) {}

  /// Adds a plugin; a second plugin of the same name is a programming error.
  void add(std::string name, std::string doc, ParamSpecs params, Factory make,
           ParamCheck check = {}) {
    if (find(name) != nullptr) throw std::logic_error(kind_ + " '" + name + "' registered twice");
    entries_.push_back(
        {{std::move(name), std::move(doc), std::move(params), std::move(check)}, std::move(make)});
  }

  /// Builds from a resolved object (the output of resolve_plugin for this kind).
  std::unique_ptr<Base> make(const json& resolved) const {
    const std::string name = resolved.at("type").get<std::string>();
    for (const auto& e : entries_)
      if (e.info.name == name) return e.make(Params(resolved));
    throw InputError("", "unknown " + kind_ + " '" + name + "'");
  }

  const std::string& kind() const override { return kind_; }
  const PluginInfo* find(std::string_view name) const override {
    for (const auto& e : entries_)
      if (e.info.name == name) return &e.info;
    return nullptr;
  }
  std::vector<const PluginInfo*> plugins() const override {
    std::vector<const PluginInfo*> out;
    for (const auto& e : entries_) out.push_back(&e.info);
    return out;
  }

 private:
  struct Entry {
    PluginInfo info;
    Factory make;
  };
  std::string kind_;
  std::vector<Entry> entries_;
};

}  // namespace foresight
