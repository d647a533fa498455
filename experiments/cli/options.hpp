// Command-line conventions shared by every command: an unknown option names
// its nearest known one ("--trails" -> "did you mean '--trials'?", the
// Levenshtein match the experiment keys use), and help lists positional
// arguments as such ("usage: foresight run EXP.json [options]"), not as
// options taking a value.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include <boost/program_options.hpp>

namespace foresight::experiments {

/// Parses `args` against `opts` and `pos`; an unknown option is rethrown as
/// a boost::program_options::error whose message suggests the nearest option.
boost::program_options::variables_map parse_options(const std::vector<std::string>& args,
                                                    const boost::program_options::options_description& opts,
                                                    const boost::program_options::positional_options_description& pos);

/// The metavariable of a positional option in usage lines ("experiment" -> "EXP.json").
std::string positional_name(const std::string& option);

/// Help: "usage: CAPTION POSITIONAL... [options]", then the options without the
/// positional ones. `caption` is the options' caption ("foresight run").
void print_help(std::ostream& out, const boost::program_options::options_description& opts,
                const boost::program_options::positional_options_description& pos);

}  // namespace foresight::experiments
