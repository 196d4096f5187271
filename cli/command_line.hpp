#pragma once
// The command line of one subcommand, through CLI11: each option declared once (name, value
// name, help, type, range), `coni SUB --help` generated from the declarations, and CLI11's
// errors given as coni's one-line InputError (exit 2) in coni's words.
//
// How a subcommand declares its command line:
//
//   CommandLine command("coni thing SPEC.yaml -o OUT.csv [options]", "What it does, in a paragraph.");
//   std::string spec, output;
//   command.positional("SPEC.yaml", spec, "the spec", "one SPEC.yaml");  // required; the last
//                                                      // words name it: "expected one SPEC.yaml"
//   command.option("-o", output, "OUT.csv", "the file to write");        // one letter: -o and --o
//   double duration_s = 20.0;                                             // the default
//   command.option("--duration", duration_s, "S", "simulated time (default 20 s)")
//       ->check(inRange(0.0, 3600.0, "s", Interval::kOpenLow));  // "must be in (0, 3600] s, got 0"
//   std::optional<std::uint64_t> seed;                            // std::optional: was it given?
//   command.option("--seed", seed, "N", "seed of every random draw");
//   std::vector<std::string> set;                                 // a vector: repeatable, in order
//   command.option("--set", set, "KEY=VALUE", "override one key");
//   bool json = false;
//   command.flag("--json", json, "print one JSON object");
//   if (!command.parse(arguments, out)) return 0;                 // --help, printed to `out`
//
// Types: std::string, double (finite), std::uint64_t and int (non-negative whole numbers),
// each optionally in std::optional, and std::vector<std::string>. A number is read as coni
// always read it (std::from_chars: no leading '+', no spaces, no hex), whatever CLI11 would
// accept. A range is a check: inRange() or mustBe() (or any CLI11 Validator, or a check that
// throws InputError naming the option); its words are the help's, after a "; " ("threads
// (default: every CPU); in [1, 1024] threads"), so that a help text never repeats a range in
// prose. An option that sets a config's field checks the range the field declares:
// declaredRange(shape, shape.member, unit). Several positionals fill in the order declared;
// positionals() takes a list. One option that several commands share belongs to one function
// (SimulatorOptions::declare in commands.hpp).
//
// From the former Arguments API: Option{name, value_name, help, repeatable} is one option()
// or flag() call (repeatable: a std::vector<std::string>); has(name) is a std::optional's
// has_value(); text(name, fallback) is value_or(fallback); all(name) the vector; number() a
// double, wholeNumber() a std::uint64_t; jobs() an int checked by wholeInRange(1, kMaxJobs,
// " threads"); parseOrHelp(argv, out, 1, "one X") is positional(..., "one X") and parse();
// simulatorOptions()/controllerOptions() are SimulatorOptions/ControllerOptions::declare.
//
// Kept by hand, and why: CLI11 reads "--NAME=" as --NAME and takes the next word for its
// value, where coni took an empty value (parse() splits it first); CLI11's numbers go
// through long double and read a leading 0 as octal (finiteNumber(), wholeNumber()); its
// messages are not coni's (parse() gives them in coni's words). One difference remains: a
// positional argument that starts with '-' (-name.csv) follows "--", as CLI11 reads it.
#include <CLI/CLI.hpp>

#include "coni/common/config.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

namespace coni::cli {

// CLI11 checks that read a value as coni does and leave it in a form CLI11's own conversion
// reads exactly (a double as hexadecimal, a whole number in decimal without leading zeros).
CLI::Validator finiteNumber();
CLI::Validator wholeNumber();

enum class Interval { kClosed, kOpenLow };
// A number in [low, high] (kOpenLow: (low, high]), else "must be in [low, high] UNIT, got X".
CLI::Validator inRange(double low, double high, const std::string& unit = "", Interval interval = Interval::kClosed);
// A number that `accepts`, else "must be WORDS, got X".
CLI::Validator mustBe(const std::string& words, std::function<bool(double)> accepts);
// A whole number in [low, high], else "must be in [low, high]UNIT, got N" (UNIT with its space).
CLI::Validator wholeInRange(std::uint64_t low, std::uint64_t high, const std::string& unit = "");

// The range a config declares for one of its fields (`member` of `shape`), as a check: the
// option and the key it sets cannot differ. A field that declares none is a bug (logic_error).
CLI::Validator rangeCheck(const Range& range, const std::string& unit);
template <class Config, class Member>
CLI::Validator declaredRange(const Config& shape, const Member& member, const std::string& unit) {
  const std::string key = fieldPath(shape, member);
  for (const ConfigEntry& entry : configSchema(shape))
    if (entry.path == key && entry.has_range) return rangeCheck(entry.range, unit);
  throw std::logic_error("declaredRange: " + key + " declares no range");
}

// A thread count `--jobs N`, N in [1, kMaxJobs]; 0 (not given) is every CPU.
inline constexpr int kMaxJobs = 1024;

class CommandLine {
 public:
  CommandLine(std::string usage, std::string summary);
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;

  // An option with a value: `name` is "--long" or, for one letter, "-o" (then --o too).
  template <typename T>
  CLI::Option* option(const std::string& name, T& into, const std::string& value_name, const std::string& help) {
    CLI::Option* added = app_.add_option(names(name), into, help)->type_name(value_name);
    using Value = typename Unwrapped<T>::type;
    if constexpr (std::is_same_v<T, std::vector<std::string>>) {
      added->allow_extra_args(false);  // one value per --set, as many --set as given
    } else if constexpr (std::is_floating_point_v<Value>) {
      added->transform(finiteNumber());
    } else if constexpr (std::is_integral_v<Value>) {
      static_assert(std::is_same_v<Value, std::uint64_t> || std::is_same_v<Value, int>, "whole numbers: uint64 or int");
      added->transform(wholeNumber());
    } else {
      static_assert(std::is_same_v<Value, std::string>, "an option's type: string, double, uint64, int or vector<string>");
    }
    return added;
  }
  CLI::Option* flag(const std::string& name, bool& into, const std::string& help);
  // One positional argument, required: `what` names it in the error when it is missing or
  // one too many is given ("expected one SPEC.yaml (see --help)").
  CLI::Option* positional(const std::string& value_name, std::string& into, const std::string& help, const std::string& what);
  // Every positional argument, at least `at_least` of them.
  CLI::Option* positionals(const std::string& value_name, std::vector<std::string>& into, const std::string& help,
                           const std::string& what, std::size_t at_least = 1);

  // Parses; throws InputError for an unknown option, a missing value, a repeated single option,
  // a value that is not a number or out of range, or the wrong positional arguments. With
  // --help (an unknown option, a missing value or a repeated option is still an error),
  // prints the help to `out` and returns false.
  bool parse(const std::vector<std::string>& arguments, std::ostream& out);
  std::string help() const;

 private:
  template <typename T> struct Unwrapped { using type = T; };
  template <typename T> struct Unwrapped<std::optional<T>> { using type = T; };
  static std::string names(const std::string& name);

  CLI::App app_;
  std::string positional_what_;
};

}  // namespace coni::cli
