#include "command_line.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "coni/common/error.hpp"

namespace coni::cli {
namespace {

// A check's words, as its CLI11 description: CLI11 appends ":" and each description to the
// value name in get_type_name(); the mark tells them from a ':' of the value name (KIND:RATE).
constexpr std::string_view kWordsMark = "\x1f";
std::string checkWords(const std::string& words) { return std::string(kWordsMark) + words; }

// An option's value name, and its checks' words, from CLI11's type name.
std::string valueName(const CLI::Option* o) {
  const std::string type = o->get_type_name();
  return type.substr(0, type.find(":" + std::string(kWordsMark)));
}
std::string checkWordsOf(const CLI::Option* o) {
  const std::string type = o->get_type_name(), separator = ":" + std::string(kWordsMark);
  std::string words;
  for (std::size_t at = type.find(separator); at != std::string::npos;) {
    const std::size_t next = type.find(separator, at + separator.size());
    words += (words.empty() ? "" : ", ") + type.substr(at + separator.size(), next == std::string::npos ? next : next - at - separator.size());
    at = next;
  }
  return words;
}

// The help in coni's layout: usage, summary, the positionals, then every option with its
// value name and help (--help last), from the declarations.
class HelpFormatter : public CLI::FormatterBase {
 public:
  explicit HelpFormatter(std::string usage) : usage_(std::move(usage)) {}
  std::string make_help(const CLI::App* app, std::string, CLI::AppFormatMode) const override {
    std::string text = "usage: " + usage_ + "\n\n" + app->get_description() + "\n\n";
    const std::vector<const CLI::Option*> positionals = app->get_options([](const CLI::Option* o) { return o->get_positional(); });
    if (!positionals.empty()) {
      text += "arguments:\n";
      for (const CLI::Option* o : positionals) text += line(valueName(o), o->get_description());
      text += "\n";
    }
    text += "options:\n";
    const CLI::Option* help = app->get_help_ptr();
    for (const CLI::Option* o : app->get_options([](const CLI::Option* o) { return !o->get_positional(); }))
      if (o != help) {
        const std::string value_name = valueName(o), ranges = checkWordsOf(o);
        text += line(displayName(o) + (value_name.empty() ? "" : " " + value_name),
                     o->get_description() + (ranges.empty() ? "" : "; " + ranges));
      }
    if (help) text += line(displayName(help), help->get_description());
    return text;
  }

  // "-o, --o" for a one-letter option (both are read; usages and docs write either), else "--name".
  static std::string displayName(const CLI::Option* o) {
    const std::vector<std::string>& longs = o->get_lnames();
    if (!longs.empty() && (longs.front().size() > 1 || o->get_snames().empty())) return "--" + longs.front();
    return "-" + o->get_snames().front() + ", --" + o->get_snames().front();
  }

 private:
  static std::string line(std::string left, const std::string& help) {
    left.insert(0, "  ");
    if (left.size() < 28) left.resize(28, ' ');
    else left += "  ";
    return left + help + "\n";
  }
  std::string usage_;
};

std::string numberText(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%a", value);  // exact: CLI11 reads it back with strtold
  return text;
}

// The value a check is given: finiteNumber() or wholeNumber() has run first and left it exact.
double checkedNumber(const std::string& text) { return std::strtod(text.c_str(), nullptr); }

// Whether `word` was an option to coni's parser before CLI11 (--anything, or - and a letter):
// such a word left over is an unknown option; any other word left over is a positional.
bool looksLikeOption(const std::string& word) {
  if (word.size() == 2 && word[0] == '-' && std::isalpha(static_cast<unsigned char>(word[1]))) return true;
  return word.size() > 2 && word.compare(0, 2, "--") == 0;
}

}  // namespace

CLI::Validator finiteNumber() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double value = 0.0;
        const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
        if (result.ec != std::errc() || result.ptr != text.data() + text.size() || !std::isfinite(value))
          return "expected a finite number, got '" + text + "'";
        text = numberText(value);
        return "";
      },
      "");
}

CLI::Validator wholeNumber() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::uint64_t value = 0;
        const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
        if (result.ec != std::errc() || result.ptr != text.data() + text.size())
          return "expected a non-negative whole number, got '" + text + "'";
        text = std::to_string(value);  // CLI11 reads a leading 0 as octal
        return "";
      },
      "");
}

CLI::Validator mustBe(const std::string& words, std::function<bool(double)> accepts) {
  return CLI::Validator(
      [words, accepts](std::string& text) -> std::string {
        const double value = checkedNumber(text);
        return accepts(value) ? "" : "must be " + words + ", got " + formatNumber(value);
      },
      checkWords(words));  // the help's words
}

CLI::Validator inRange(double low, double high, const std::string& unit, Interval interval) {
  const bool open_low = interval == Interval::kOpenLow;
  const std::string words = std::string(open_low ? "in (" : "in [") + formatNumber(low) + ", " + formatNumber(high) + "]" +
                            (unit.empty() ? "" : " " + unit);
  return mustBe(words, [low, high, open_low](double x) { return (open_low ? x > low : x >= low) && x <= high; });
}

CLI::Validator rangeCheck(const Range& range, const std::string& unit) {
  return mustBe(range.text() + (unit.empty() ? "" : " " + unit), [range](double x) { return range.contains(x); });
}

CLI::Validator wholeInRange(std::uint64_t low, std::uint64_t high, const std::string& unit) {
  return CLI::Validator(
      [low, high, unit](std::string& text) -> std::string {
        const std::uint64_t value = std::strtoull(text.c_str(), nullptr, 10);
        if (value >= low && value <= high) return "";
        return "must be in [" + std::to_string(low) + ", " + std::to_string(high) + "]" + unit + ", got " + std::to_string(value);
      },
      checkWords("in [" + std::to_string(low) + ", " + std::to_string(high) + "]" + unit));
}

CommandLine::CommandLine(std::string usage, std::string summary) : app_(std::move(summary)) {
  app_.formatter(std::make_shared<HelpFormatter>(std::move(usage)));
  app_.set_help_flag("-h,--help", "this text");
  // Left-over words are sorted in parse(): an unknown option, or a positional too many.
  app_.allow_extras();
}

std::string CommandLine::names(const std::string& name) {
  // One letter: -o, and --o as coni's parser took it.
  if (name.size() == 2 && name[0] == '-') return name + ",-" + name;
  return name;
}

CLI::Option* CommandLine::flag(const std::string& name, bool& into, const std::string& help) {
  return app_.add_flag(names(name), into, help)->multi_option_policy(CLI::MultiOptionPolicy::Throw)->disable_flag_override();
}

CLI::Option* CommandLine::positional(const std::string& value_name, std::string& into, const std::string& help,
                                     const std::string& what) {
  positional_what_ = what;
  return app_.add_option(value_name, into, help)->type_name(value_name)->required();
}

CLI::Option* CommandLine::positionals(const std::string& value_name, std::vector<std::string>& into, const std::string& help,
                                      const std::string& what, std::size_t at_least) {
  positional_what_ = what;
  CLI::Option* added = app_.add_option(value_name, into, help)->type_name(value_name);
  if (at_least > 0) added->required()->expected(static_cast<int>(at_least), CLI::detail::expected_max_vector_size);
  return added;
}

std::string CommandLine::help() const { return app_.help(); }

bool CommandLine::parse(const std::vector<std::string>& arguments, std::ostream& out) {
  // CLI11 reads --NAME= (an empty value) as --NAME and takes the next word for its value;
  // coni read an empty value. Split into --NAME and "" so that CLI11 reads it so too.
  std::vector<std::string> words;
  bool value_next = false, positional_only = false;
  for (const std::string& word : arguments) {
    const bool is_value = value_next || positional_only;
    value_next = false;
    if (!is_value && word == "--") positional_only = true;
    if (!is_value && word.size() > 3 && word.compare(0, 2, "--") == 0 && word.find('=') == word.size() - 1) {
      const CLI::Option* o = app_.get_option_no_throw(word.substr(0, word.size() - 1));
      if (o && !o->get_positional() && o->get_items_expected_min() > 0) {
        words.push_back(word.substr(0, word.size() - 1));
        words.emplace_back();
        continue;
      }
    }
    if (!is_value && word.size() >= 2 && word[0] == '-' && word.find('=') == std::string::npos) {
      const CLI::Option* o = app_.get_option_no_throw(word);
      value_next = o && !o->get_positional() && o->get_items_expected_min() > 0;
    }
    words.push_back(word);
  }
  std::reverse(words.begin(), words.end());  // CLI11 parses from the back

  // A word's error (an unknown option, a missing value, an option twice) is one even beside
  // --help; a value's (not a number, out of range, the positionals) is not.
  std::optional<InputError> word_error, value_error;
  bool help_asked = false;
  const auto option_name = [this](const std::string& name) {
    const CLI::Option* o = app_.get_option_no_throw(name);
    if (!o) o = app_.get_option_no_throw("--" + name);
    if (!o) o = app_.get_option_no_throw("-" + name);
    return o;
  };
  const auto positionalError = [this] { return InputError("expected " + positional_what_ + " (see --help)"); };
  try {
    app_.parse(words);
  } catch (const CLI::CallForHelp&) {
    help_asked = true;
  } catch (const CLI::ArgumentMismatch& error) {
    const std::string text = error.what();
    const std::size_t colon = text.find(": "), given = text.find(" was given a disallowed flag override");
    const CLI::Option* o = option_name(text.substr(0, given != std::string::npos ? given : colon));
    if (!o) {
      word_error.emplace(text);
    } else if (o->get_positional()) {
      value_error.emplace(positionalError());
    } else {
      const std::string name = "option '" + o->get_name() + "'";
      if (given != std::string::npos) word_error.emplace(name + " takes no value");
      else if (text.find(" missing", colon) != std::string::npos) word_error.emplace(name + " needs a value " + valueName(o));
      else if (text.find("At Most", colon) != std::string::npos) word_error.emplace(name + " given twice");
      else word_error.emplace(text);
    }
  } catch (const CLI::RequiredError&) {  // only positionals are required
    value_error.emplace(positionalError());
  } catch (const CLI::ValidationError& error) {  // "--NAME: what the check said"
    const std::string text = error.what();
    const std::size_t colon = text.find(": ");
    value_error.emplace(colon == std::string::npos ? text : "option '" + text.substr(0, colon) + "'" + text.substr(colon));
  } catch (const CLI::ParseError& error) {
    value_error.emplace(error.what());
  } catch (const InputError& error) {  // a check that names its option itself
    value_error.emplace(error);
  }
  std::vector<std::string> left_over;
  for (const std::string& word : app_.remaining()) {
    if (word == "--") continue;  // CLI11's end of options
    if (looksLikeOption(word)) throw InputError("unknown option '" + word + "' (see --help)");
    left_over.push_back(word);
  }
  if (word_error) throw *word_error;
  if (help_asked || app_.get_help_ptr()->count() > 0) {  // a value's error stops CLI11 before it looks at --help
    out << help();
    return false;
  }
  if (value_error) throw *value_error;
  if (!left_over.empty()) {
    if (positional_what_.empty()) throw InputError("unexpected argument '" + left_over.front() + "'");
    throw positionalError();
  }
  return true;
}

}  // namespace coni::cli
