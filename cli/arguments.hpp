#pragma once
// Command-line options of one subcommand: declared once, parsed strictly (an unknown option
// is an InputError), and printed as that subcommand's --help.
#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <vector>

namespace coni::cli {

struct Option {
  std::string name;        // without the leading dashes
  std::string value_name;  // empty for a flag
  std::string help;
  bool repeatable = false;
};

class Arguments {
 public:
  Arguments(std::string usage, std::string summary, std::vector<Option> options);
  // Throws InputError for an unknown option, a missing value or a repeated single option.
  void parse(const std::vector<std::string>& arguments);
  // parse(), then: on --help print the help to `out` and return false; otherwise require
  // exactly `positional_count` positional arguments (`what` names them in the error).
  bool parseOrHelp(const std::vector<std::string>& arguments, std::ostream& out, std::size_t positional_count = 0,
                   const std::string& what = "");

  bool helpRequested() const { return help_requested_; }
  std::string help() const;
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::string text(const std::string& name, const std::string& fallback = "") const;
  std::vector<std::string> all(const std::string& name) const;
  double number(const std::string& name, double fallback) const;
  std::uint64_t wholeNumber(const std::string& name, std::uint64_t fallback) const;
  // A thread count `--NAME N`, N in [1, kMaxJobs]; 0 when not given (every CPU).
  int jobs(const std::string& name = "jobs") const;
  static constexpr int kMaxJobs = 1024;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  const Option* find(const std::string& name) const;
  std::string usage_, summary_;
  std::vector<Option> options_;
  std::map<std::string, std::vector<std::string>> values_;
  std::vector<std::string> positional_;
  bool help_requested_ = false;
};

}  // namespace coni::cli
