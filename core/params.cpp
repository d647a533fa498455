#include "core/params.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/error.hpp"

namespace foresight {

const char* type_name(ParamType t) {
  switch (t) {
    case ParamType::boolean: return "boolean";
    case ParamType::integer: return "integer";
    case ParamType::number: return "number";
    case ParamType::string: return "string";
    case ParamType::choice: return "string";
    case ParamType::cell: return "cell [x, y]";
    case ParamType::plugin: return "object";
    case ParamType::path: return "path";
  }
  return "?";
}

namespace {
std::string num_text(double v) {
  if (std::isinf(v)) return v < 0 ? "-inf" : "inf";
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

// JSON pointer escaping (RFC 6901).
std::string escape_token(std::string_view key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}
}  // namespace

std::string ParamSpec::range_text() const {
  switch (type) {
    case ParamType::integer:
    case ParamType::number:
      if (std::isinf(min) && std::isinf(max)) return "any";
      return "[" + num_text(min) + ", " + num_text(max) + "]";
    case ParamType::choice: return "one of " + join(choices, ", ");
    case ParamType::plugin: return "a registered " + kind;
    case ParamType::cell: return "[x, y] inside the grid";
    case ParamType::path: return "relative to the experiment file";
    default: return "";
  }
}

namespace param {
ParamSpec boolean(std::string name, bool def, std::string doc) {
  ParamSpec p;
  p.name = std::move(name);
  p.type = ParamType::boolean;
  p.default_value = def;
  p.doc = std::move(doc);
  return p;
}
ParamSpec integer(std::string name, long long def, double min, double max, std::string doc) {
  ParamSpec p;
  p.name = std::move(name);
  p.type = ParamType::integer;
  p.default_value = def;
  p.min = min;
  p.max = max;
  p.doc = std::move(doc);
  return p;
}
ParamSpec number(std::string name, double def, double min, double max, std::string doc) {
  ParamSpec p = integer(std::move(name), 0, min, max, std::move(doc));
  p.type = ParamType::number;
  p.default_value = def;
  return p;
}
ParamSpec string(std::string name, std::string def, std::string doc) {
  ParamSpec p;
  p.name = std::move(name);
  p.type = ParamType::string;
  p.default_value = std::move(def);
  p.doc = std::move(doc);
  return p;
}
ParamSpec choice(std::string name, std::string def, std::vector<std::string> choices,
                 std::string doc) {
  ParamSpec p = string(std::move(name), std::move(def), std::move(doc));
  p.type = ParamType::choice;
  p.choices = std::move(choices);
  return p;
}
ParamSpec cell(std::string name, std::string doc) {
  ParamSpec p;
  p.name = std::move(name);
  p.type = ParamType::cell;
  p.default_value = nullptr;
  p.doc = std::move(doc);
  return p;
}
ParamSpec path(std::string name, std::string def, std::string doc) {
  ParamSpec p = string(std::move(name), std::move(def), std::move(doc));
  p.type = ParamType::path;
  return p;
}
ParamSpec plugin(std::string name, std::string kind, std::string default_type, std::string doc) {
  ParamSpec p;
  p.name = std::move(name);
  p.type = ParamType::plugin;
  p.kind = std::move(kind);
  p.default_value = json{{"type", std::move(default_type)}};
  p.doc = std::move(doc);
  return p;
}
}  // namespace param

TableLookup lookup_in(std::vector<const PluginTable*> tables) {
  return [tables = std::move(tables)](std::string_view kind) -> const PluginTable* {
    for (const auto* t : tables)
      if (t->kind() == kind) return t;
    return nullptr;
  };
}

void input_error(const Location& at, const std::string& what) {
  throw InputError(at.text(), what, at.pointer.empty() ? "/" : at.pointer);
}

Location Location::child(std::string_view key) const {
  return {file, pointer + "/" + escape_token(key)};
}
Location Location::child(size_t index) const { return {file, pointer + "/" + std::to_string(index)}; }
std::string Location::text() const { return at_pointer(file, pointer); }

std::string nearest(std::string_view word, const std::vector<std::string>& candidates) {
  auto distance = [](std::string_view a, std::string_view b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
      size_t diag = row[0];
      row[0] = i;
      for (size_t j = 1; j <= b.size(); ++j) {
        size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
        diag = up;
      }
    }
    return row[b.size()];
  };
  std::string best;
  size_t best_d = std::max<size_t>(3, word.size() / 2) + 1;
  for (const auto& c : candidates) {
    size_t d = distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

namespace {

std::string json_text(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

[[noreturn]] void fail(const Location& at, const std::string& what) { input_error(at, what); }

json check_value(const ParamSpec& spec, const json& v, const Location& at,
                 const TableLookup& tables) {
  auto expected = [&](const std::string& what) {
    fail(at, "expected " + what + " for '" + spec.name + "', got " + json_text(v));
  };
  switch (spec.type) {
    case ParamType::boolean:
      if (!v.is_boolean()) expected("a boolean");
      return v;
    case ParamType::integer: {
      if (!v.is_number_integer()) {
        // 3.0 is accepted as 3; 3.5 is not.
        if (!(v.is_number_float() && std::isfinite(v.get<double>()) &&
              std::floor(v.get<double>()) == v.get<double>() && std::abs(v.get<double>()) < 9e15))
          expected("an integer in " + spec.range_text());
      }
      const double d = v.get<double>();
      if (d < spec.min || d > spec.max)
        fail(at, "'" + spec.name + "' = " + json_text(v) + " is out of range " + spec.range_text());
      return json(v.get<long long>());
    }
    case ParamType::number: {
      if (!v.is_number()) expected("a number in " + spec.range_text());
      const double d = v.get<double>();
      if (!std::isfinite(d) || d < spec.min || d > spec.max)
        fail(at, "'" + spec.name + "' = " + json_text(v) + " is out of range " + spec.range_text());
      return v;
    }
    case ParamType::string:
      if (!v.is_string()) expected("a string");
      return v;
    case ParamType::choice: {
      if (!v.is_string()) expected(spec.range_text());
      const auto s = v.get<std::string>();
      if (std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end()) {
        std::string hint = nearest(s, spec.choices);
        fail(at, "'" + spec.name + "' = \"" + s + "\" is not " + spec.range_text() +
                     (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
      }
      return v;
    }
    case ParamType::cell:
      if (v.is_null()) return v;
      if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() ||
          !v[1].is_number_integer())
        expected("a cell [x, y] of two integers");
      return v;
    case ParamType::path: {
      if (!v.is_string()) expected("a file path (string)");
      const std::filesystem::path given(v.get<std::string>());
      if (given.empty() || given.is_absolute()) return v;
      const std::filesystem::path base = std::filesystem::path(at.file).parent_path();
      return json((base / given).lexically_normal().generic_string());
    }
    case ParamType::plugin: {
      const std::string def = spec.default_value.value("type", "");
      return resolve_plugin(spec.kind, v, at, tables, def);
    }
  }
  return v;
}

}  // namespace

json resolve_params(const ParamSpecs& specs, const json& given, const Location& at,
                    const TableLookup& tables) {
  if (!given.is_object()) fail(at, "expected an object, got " + json_text(given));
  std::vector<std::string> known;
  for (const auto& s : specs) known.push_back(s.name);
  for (auto it = given.begin(); it != given.end(); ++it) {
    if (it.key() == "type") continue;
    if (std::find(known.begin(), known.end(), it.key()) == known.end()) {
      std::string hint = nearest(it.key(), known);
      fail(at.child(it.key()),
           "unknown key '" + it.key() + "'" +
               (hint.empty() ? (known.empty() ? " (this takes no parameters)"
                                              : " (known: " + join(known, ", ") + ")")
                             : " (did you mean '" + hint + "'?)"));
    }
  }
  json out = json::object();
  for (const auto& s : specs) {
    auto it = given.find(s.name);
    if (it != given.end()) {
      out[s.name] = check_value(s, *it, at.child(s.name), tables);
    } else if (s.type == ParamType::plugin) {
      out[s.name] = check_value(s, s.default_value, at.child(s.name), tables);
    } else {
      out[s.name] = s.default_value;
    }
  }
  return out;
}

json resolve_plugin(std::string_view kind, const json& given, const Location& at,
                    const TableLookup& tables, std::string_view default_type) {
  const PluginTable* table = tables ? tables(kind) : nullptr;
  if (table == nullptr) throw std::logic_error("no registry of kind " + std::string(kind));
  json obj = given.is_string() ? json{{"type", given}} : given;
  if (!obj.is_object())
    fail(at, "expected a " + std::string(kind) + " object {\"type\": ...} or its name, got " +
                 json_text(given));
  std::string name;
  if (auto t = obj.find("type"); t != obj.end()) {
    if (!t->is_string()) fail(at.child("type"), "expected a string naming a " + std::string(kind));
    name = t->get<std::string>();
  } else if (!default_type.empty()) {
    name = std::string(default_type);
  } else {
    fail(at, "missing \"type\": which " + std::string(kind) + "?");
  }
  const PluginInfo* info = table->find(name);
  if (info == nullptr) {
    std::vector<std::string> names;
    for (const auto* p : table->plugins()) names.push_back(p->name);
    std::string hint = nearest(name, names);
    fail(given.is_string() ? at : at.child("type"),
         "unknown " + std::string(kind) + " '" + name + "'" +
             (hint.empty() ? "" : " (did you mean '" + hint + "'?)") +
             "; registered: " + join(names, ", "));
  }
  json out = resolve_params(info->params, obj, at, tables);
  if (info->check) info->check(out, at);
  out["type"] = name;
  return out;
}

}  // namespace foresight
