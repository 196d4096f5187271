// The command line's layer over CLI11: coni's one-line errors in coni's words, numbers read
// exactly as std::from_chars reads them, and --help beside bad values but not beside bad words.
#include <gtest/gtest.h>

#include <charconv>
#include <cstring>
#include <optional>
#include <sstream>

#include "command_line.hpp"
#include "coni/common/error.hpp"

namespace coni::cli {
namespace {

// A command with one option of each kind, parsed from `words`.
struct Example {
  CommandLine command{"coni example SPEC.yaml [options]", "An example."};
  std::string spec;
  std::optional<std::string> output;
  std::optional<double> duration_s;
  std::optional<std::uint64_t> seed;
  std::vector<std::string> set;
  bool json = false;
  std::ostringstream out;

  Example() {
    command.positional("SPEC.yaml", spec, "the spec", "one SPEC.yaml");
    command.option("-o", output, "OUT.csv", "the file to write");
    command.option("--duration", duration_s, "S", "simulated time")->check(inRange(0.0, 3600.0, "s", Interval::kOpenLow));
    command.option("--seed", seed, "N", "seed");
    command.option("--set", set, "KEY=VALUE", "override one key");
    command.flag("--json", json, "print one JSON object");
  }
  bool parse(const std::vector<std::string>& words) { return command.parse(words, out); }
};

// The message of the InputError that parsing `words` throws ("" when none is thrown).
std::string errorOf(const std::vector<std::string>& words) {
  Example example;
  try {
    example.parse(words);
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

TEST(CommandLine, ErrorsAreCONIsOneLineWordsNamingTheOptionAndValue) {
  EXPECT_EQ(errorOf({"s.yaml", "--bogus"}), "unknown option '--bogus' (see --help)");
  EXPECT_EQ(errorOf({"s.yaml", "-x"}), "unknown option '-x' (see --help)");
  EXPECT_EQ(errorOf({"s.yaml", "--duration"}), "option '--duration' needs a value S");
  EXPECT_EQ(errorOf({"s.yaml", "--duration", "1", "--duration", "2"}), "option '--duration' given twice");
  EXPECT_EQ(errorOf({"s.yaml", "--json", "--json"}), "option '--json' given twice");
  EXPECT_EQ(errorOf({"s.yaml", "--json=yes"}), "option '--json' takes no value");
  EXPECT_EQ(errorOf({"s.yaml", "--duration", "fast"}), "option '--duration': expected a finite number, got 'fast'");
  EXPECT_EQ(errorOf({"s.yaml", "--duration", "nan"}), "option '--duration': expected a finite number, got 'nan'");
  EXPECT_EQ(errorOf({"s.yaml", "--duration", "0"}), "option '--duration': must be in (0, 3600] s, got 0");
  EXPECT_EQ(errorOf({"s.yaml", "--seed", "-1"}), "option '--seed': expected a non-negative whole number, got '-1'");
  EXPECT_EQ(errorOf({"s.yaml", "--seed", "1.5"}), "option '--seed': expected a non-negative whole number, got '1.5'");
  EXPECT_EQ(errorOf({}), "expected one SPEC.yaml (see --help)");
  EXPECT_EQ(errorOf({"a.yaml", "b.yaml"}), "expected one SPEC.yaml (see --help)");
}

TEST(CommandLine, ACommandWithoutPositionalsNamesTheWordItDidNotExpect) {
  CommandLine command("coni bare", "No positionals.");
  std::ostringstream out;
  try {
    command.parse({"stray"}, out);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "unexpected argument 'stray'");
  }
}

TEST(CommandLine, ValuesAreTakenAsCONIsParserTookThem) {
  Example e;
  ASSERT_TRUE(e.parse({"--set", "a=1", "s.yaml", "--o=out.csv", "--set", "--b=2", "--duration=2.5", "--seed", "007"}));
  EXPECT_EQ(e.spec, "s.yaml");
  EXPECT_EQ(e.output, "out.csv");               // -o is --o too
  EXPECT_EQ(e.set, (std::vector<std::string>{"a=1", "--b=2"}));  // repeatable, in order; the next word whatever it is
  EXPECT_EQ(e.duration_s, 2.5);
  EXPECT_EQ(e.seed, 7u);                         // decimal, not CLI11's octal
  EXPECT_FALSE(e.json);

  Example empty;  // --NAME= is an empty value, not the next word
  ASSERT_TRUE(empty.parse({"s.yaml", "-o", "", "--set=", "--json"}));
  EXPECT_EQ(empty.output, "");
  EXPECT_EQ(empty.set, (std::vector<std::string>{""}));
  EXPECT_TRUE(empty.json);
}

TEST(CommandLine, NumbersAreExactlyWhatFromCharsReads) {
  // Just above the midpoint between 1 and the next double: from_chars rounds up; CLI11 alone
  // reads through long double (strtold), lands on the midpoint and rounds to even, down to 1.
  const char* above_midpoint = "1.000000000000000111022302462515654042363166809082031250001";
  double through_long_double = 0.0;
  ASSERT_TRUE(CLI::detail::lexical_cast(std::string(above_midpoint), through_long_double));
  EXPECT_EQ(through_long_double, 1.0);
  for (const char* text : {"0.1", "0.31", "-1", "1e-300", "2.2250738585072014e-308", "0.30000000000000004",
                           "123456789.123456789", "9007199254740993", above_midpoint}) {
    double expected = 0.0;
    std::from_chars(text, text + std::strlen(text), expected);
    CommandLine command("coni number", "One number.");
    std::optional<double> x;
    command.option("--x", x, "X", "a number");
    std::ostringstream out;
    ASSERT_TRUE(command.parse({"--x", text}, out)) << text;
    EXPECT_EQ(*x, expected) << text;  // bit for bit: no tolerance
  }
}

TEST(CommandLine, HelpIsPrintedBesideABadValueButNotBesideABadWord) {
  Example e;
  EXPECT_FALSE(e.parse({"--duration", "S", "--help"}));  // a placeholder value and no SPEC: the help
  EXPECT_EQ(e.out.str().rfind("usage: coni example SPEC.yaml [options]\n", 0), 0u);
  // The range comes from the check, after the help's words; a one-letter option shows both spellings.
  EXPECT_NE(e.out.str().find("  --duration S              simulated time; in (0, 3600] s\n"), std::string::npos) << e.out.str();
  EXPECT_NE(e.out.str().find("  -o, --o OUT.csv           the file to write\n"), std::string::npos) << e.out.str();
  EXPECT_EQ(errorOf({"--bogus", "--help"}), "unknown option '--bogus' (see --help)");
  EXPECT_EQ(errorOf({"--help", "--duration"}), "option '--duration' needs a value S");
}

}  // namespace
}  // namespace coni::cli
