#include "experiments/cli/options.hpp"

#include <limits>
#include <set>
#include <sstream>

#include "core/params.hpp"

namespace foresight::experiments {

namespace po = boost::program_options;

namespace {
std::vector<std::string> positional_options(const po::positional_options_description& pos) {
  std::vector<std::string> out;
  const unsigned n = pos.max_total_count();
  const unsigned shown = n == std::numeric_limits<unsigned>::max() ? 16 : n;
  for (unsigned i = 0; i < shown; ++i) {
    const std::string& name = pos.name_for_position(i);
    if (out.empty() || out.back() != name) out.push_back(name);
  }
  return out;
}
// The caption an options_description was made with (Boost 1.74 has no accessor:
// its printed form starts with "CAPTION:").
std::string caption_of(const po::options_description& opts) {
  std::ostringstream o;
  o << opts;
  std::string first = o.str().substr(0, o.str().find('\n'));
  if (!first.empty() && first.back() == ':') first.pop_back();
  return first;
}
}  // namespace

po::variables_map parse_options(const std::vector<std::string>& args, const po::options_description& opts,
                                const po::positional_options_description& pos) {
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(args).options(opts).positional(pos).run(), vm);
  } catch (const po::unknown_option& e) {
    std::string given = e.get_option_name();
    const bool dashes = given.rfind("--", 0) == 0;
    const std::string bare = given.substr(given.find_first_not_of('-') == std::string::npos ? 0 : given.find_first_not_of('-'));
    std::vector<std::string> names;
    for (const auto& o : opts.options())
      if (!o->long_name().empty()) names.push_back(o->long_name());
    const std::string hint = dashes || bare.size() > 1 ? nearest(bare, names) : "";
    throw po::error("unrecognised option '" + given + "'" + (hint.empty() ? "" : " (did you mean '--" + hint + "'?)") +
                    "; '" + caption_of(opts) + " --help' lists the options");
  }
  po::notify(vm);
  return vm;
}

std::string positional_name(const std::string& option) {
  if (option == "experiment") return "EXP.json";
  if (option == "dir") return "DIR";
  if (option == "dirs") return "DIR...";
  if (option == "files") return "OUT.db IN.db...";
  if (option == "action") return "check|update";
  if (option == "baseline") return "BASELINE.json";
  if (option == "scen") return "FILE.scen";
  if (option == "shell") return "bash|zsh";
  std::string up;
  for (char c : option) up += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return up;
}

void print_help(std::ostream& out, const po::options_description& opts, const po::positional_options_description& pos) {
  const auto positional = positional_options(pos);
  out << "usage: " << caption_of(opts);
  for (const auto& p : positional) out << " " << positional_name(p);
  out << " [options]\n";
  po::options_description visible("options");
  const std::set<std::string> hidden(positional.begin(), positional.end());
  for (const auto& o : opts.options())
    if (!hidden.count(o->long_name())) visible.add(o);
  out << visible;
}

}  // namespace foresight::experiments
