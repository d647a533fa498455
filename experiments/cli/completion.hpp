// Shell completion for bash and zsh (`foresight completion bash|zsh`),
// generated from the commands' option tables (boost::program_options) and
// the plugin registry, so that a new option or plugin completes without
// editing a script. Install: `foresight completion bash >
// ~/.local/share/bash-completion/completions/foresight`, or for zsh a file
// `_foresight` in a directory of $fpath (docs/experiments.md, "Shell
// completion").
#pragma once

#include <map>
#include <string>
#include <vector>

#include <boost/program_options/options_description.hpp>

namespace foresight::experiments {

/// What a value completes to: "" nothing (a number, a free word), "dir" a
/// directory, "file" any file, "file:EXT" files ending in .EXT (and
/// directories), "words:A B C" one of the words.
using ValueKind = std::string;

struct CompletionOption {
  std::string long_name, short_name, description;  // short_name: "" or one letter
  bool takes_value = false;
  ValueKind value;
};

struct CompletionCommand {
  std::string name, summary;
  std::vector<CompletionOption> options;
  ValueKind positional;  // what its positional arguments complete to
};

/// The options of `opts` (their long and short names, whether they take a
/// value); `values` gives the kind of an option's value by long name, and
/// names listed in `hidden` (positional arguments) are left out.
std::vector<CompletionOption> completion_options(const boost::program_options::options_description& opts,
                                                 const std::map<std::string, ValueKind>& values,
                                                 const std::vector<std::string>& hidden);

/// A bash completion script (a function and `complete -F`).
std::string bash_completion(const std::vector<CompletionCommand>& commands);

/// A zsh completion script (#compdef, _arguments per command).
std::string zsh_completion(const std::vector<CompletionCommand>& commands);

}  // namespace foresight::experiments
