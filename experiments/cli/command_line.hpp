// The foresight program as a library function: a user's own program keeps
// every command (run, report, track, ...) and adds its plugins in a few lines:
//
//   int main(int argc, char** argv) {
//     foresight::experiments::Plugins plugins;
//     foresight::experiments::register_builtin(plugins);
//     my_lab::register_plugins(plugins);  // estimators, planners, ...
//     return foresight::experiments::run_command_line(argc, argv, plugins);
//   }
//
// The stock program (cli/program.cpp) is exactly that without the third line;
// plugin libraries (spec/plugin.hpp) need no program of their own.
#pragma once

#include "experiments/spec/plugins.hpp"

namespace foresight::experiments {

/// Runs `argv[1]` with its arguments, as the `foresight` program does
/// (docs/experiments.md), with the plugins in `plugins` (plugin libraries
/// named by --plugin or an experiment file are loaded into it). Returns the
/// exit status: 0 done, 1 an internal error or a failed baseline check, 2
/// bad input or usage (one line on stderr).
int run_command_line(int argc, char** argv, Plugins& plugins);

}  // namespace foresight::experiments
