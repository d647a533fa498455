// Loading plugin libraries (spec/plugin.hpp) into a program's Plugins.
//
// load_plugin_library() opens a shared object with dlopen(RTLD_NOW |
// RTLD_LOCAL), checks its ABI tag against this program's before it runs any
// of its code beyond the tag function, and calls its registration function.
// Every failure is an InputError naming the file, so the program exits 2
// with one line: not a regular file, dlopen's message (missing symbols, a
// wrong architecture), not a foresight plugin (no foresight_plugin_abi_v1),
// another ABI ("built for ...; this program is ..."), a plugin name already
// registered. Loaded libraries stay loaded until the process ends (their
// factories live in the registries). The same file loaded twice (by
// --plugin and an experiment's "plugins") registers once.
//
// The library's SHA-256 is recorded with results (the results' `plugins`
// table) so that a result names the exact code that produced it.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "experiments/spec/plugins.hpp"

namespace foresight::experiments {

/// This program's plugin ABI tag (FORESIGHT_PLUGIN_ABI of spec/plugin.hpp).
const char* plugin_abi();

/// Loads the library at `path` into `plugins` (see above) and appends it to
/// plugins.loaded; `where` names the place the path came from in errors
/// ("--plugin", "FILE: /plugins/0").
void load_plugin_library(const std::string& path, Plugins& plugins, const std::string& where = "--plugin");

/// The library paths of an experiment file's top-level "plugins" array
/// (relative paths are relative to the file's directory); [] without one.
/// A value that is not an array of non-empty strings is an InputError at its
/// JSON pointer.
std::vector<std::string> plugin_paths(const nlohmann::json& doc, const std::string& file);

/// Hex SHA-256 of a file's bytes (OpenSSL's EVP interface).
std::string file_sha256(const std::string& path);

}  // namespace foresight::experiments
