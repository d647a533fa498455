// Shared by the fuzz targets: the input as a file in a scratch directory of
// this process, and the rule every parser keeps: it returns or throws
// InputError (with a message); anything else escapes and is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.hpp"
#include "experiments/spec/plugins.hpp"

namespace foresight::fuzz {

/// Every built-in plugin, registered once per process (never freed: a
/// fuzz process ends by exiting).
inline const experiments::Plugins& builtin_plugins() {
  static const experiments::Plugins* plugins = [] {
    auto* p = new experiments::Plugins;
    experiments::register_builtin(*p);
    return p;
  }();
  return *plugins;
}

inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("foresight-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// Writes bytes to scratch()/name and returns the path.
inline std::string write_file(const std::string& name, const char* data, size_t size) {
  const auto p = scratch() / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(data, static_cast<std::streamsize>(size));
  return p.string();
}

/// Runs f; an InputError must say something. Other exceptions propagate (a crash).
template <class F>
void expect_input_error_or_success(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    if (std::string(e.what()).empty()) std::abort();
  }
}

}  // namespace foresight::fuzz
