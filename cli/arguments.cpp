#include "arguments.hpp"

#include <cctype>
#include <charconv>
#include <cmath>

#include "coni/common/error.hpp"

namespace coni::cli {

Arguments::Arguments(std::string usage, std::string summary, std::vector<Option> options)
    : usage_(std::move(usage)), summary_(std::move(summary)), options_(std::move(options)) {}

const Option* Arguments::find(const std::string& name) const {
  for (const Option& option : options_)
    if (option.name == name) return &option;
  return nullptr;
}

void Arguments::parse(const std::vector<std::string>& arguments) {
  for (std::size_t i = 0; i < arguments.size(); ++i) {
    const std::string& argument = arguments[i];
    if (argument == "--help" || argument == "-h") {
      help_requested_ = true;
      continue;
    }
    const bool short_option = argument.size() == 2 && argument[0] == '-' && std::isalpha(static_cast<unsigned char>(argument[1]));
    if (!short_option && (argument.rfind("--", 0) != 0 || argument.size() == 2)) {
      positional_.push_back(argument);
      continue;
    }
    std::string name = argument.substr(short_option ? 1 : 2), value;
    bool inline_value = false;
    if (const auto equals = name.find('='); equals != std::string::npos) {
      value = name.substr(equals + 1);
      name = name.substr(0, equals);
      inline_value = true;
    }
    const Option* option = find(name);
    if (!option) throw InputError("unknown option '" + argument + "' (see --help)");
    if (option->value_name.empty()) {
      if (inline_value) throw InputError("option '--" + name + "' takes no value");
      value = "true";
    } else if (!inline_value) {
      if (i + 1 >= arguments.size()) throw InputError("option '--" + name + "' needs a value " + option->value_name);
      value = arguments[++i];
    }
    auto& slot = values_[name];
    if (!slot.empty() && !option->repeatable) throw InputError("option '--" + name + "' given twice");
    slot.push_back(value);
  }
}

bool Arguments::parseOrHelp(const std::vector<std::string>& arguments, std::ostream& out, std::size_t positional_count,
                            const std::string& what) {
  parse(arguments);
  if (help_requested_) {
    out << help();
    return false;
  }
  if (positional_.size() != positional_count) {
    if (positional_count == 0) throw InputError("unexpected argument '" + positional_[0] + "'");
    throw InputError("expected " + what + " (see --help)");
  }
  return true;
}

std::string Arguments::help() const {
  std::string text = "usage: " + usage_ + "\n\n" + summary_ + "\n\noptions:\n";
  for (const Option& option : options_) {
    std::string left = (option.name.size() == 1 ? "  -" : "  --") + option.name + (option.value_name.empty() ? "" : " " + option.value_name);
    if (left.size() < 28) left.resize(28, ' ');
    else left += "  ";
    text += left + option.help + "\n";
  }
  text += "  --help                    this text\n";
  return text;
}

std::string Arguments::text(const std::string& name, const std::string& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second.back();
}

std::vector<std::string> Arguments::all(const std::string& name) const {
  const auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

double Arguments::number(const std::string& name, double fallback) const {
  if (!has(name)) return fallback;
  const std::string value = text(name);
  double parsed = 0.0;
  const auto result = std::from_chars(value.data(), value.data() + value.size(), parsed);
  if (result.ec != std::errc() || result.ptr != value.data() + value.size() || !std::isfinite(parsed))
    throw InputError("option '--" + name + "': expected a finite number, got '" + value + "'");
  return parsed;
}

std::uint64_t Arguments::wholeNumber(const std::string& name, std::uint64_t fallback) const {
  if (!has(name)) return fallback;
  const std::string value = text(name);
  std::uint64_t parsed = 0;
  const auto result = std::from_chars(value.data(), value.data() + value.size(), parsed);
  if (result.ec != std::errc() || result.ptr != value.data() + value.size())
    throw InputError("option '--" + name + "': expected a non-negative whole number, got '" + value + "'");
  return parsed;
}

int Arguments::jobs(const std::string& name) const {
  if (!has(name)) return 0;
  const std::uint64_t value = wholeNumber(name, 0);
  if (value < 1 || value > static_cast<std::uint64_t>(kMaxJobs))
    throw InputError("option '--" + name + "': must be in [1, " + std::to_string(kMaxJobs) + "] threads, got " + std::to_string(value));
  return static_cast<int>(value);
}

}  // namespace coni::cli
