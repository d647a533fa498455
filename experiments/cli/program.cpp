// The stock `foresight` program: the built-in plugins and the command line.
#include "experiments/cli/command_line.hpp"

int main(int argc, char** argv) {
  foresight::experiments::Plugins plugins;
  foresight::experiments::register_builtin(plugins);
  return foresight::experiments::run_command_line(argc, argv, plugins);
}
