#include "coni/common/json_read.hpp"

#include <array>
#include <cstddef>
#include <iterator>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "coni/common/json.hpp"

// The only translation unit that includes nlohmann-json (it is slow to compile): every reader
// here handles its SAX events through one virtual interface, so that the parser is compiled
// once, and calls the JSON parser that json::sax_parse calls, which would also compile the
// binary formats' reader (about 4 of this file's 9 s).
namespace coni {
namespace {

using Json = nlohmann::json;

// The text as nlohmann's lexer reads it, one character at a time, recording how far it has
// read: an event's handler can then find its token in the text (nlohmann hands over an
// integer's value only, and reads "-0" as 0; a member is a slice of the text).
class Cursor {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  Cursor(const char* at, const char** read_to) : at_(at), read_to_(read_to) {}
  reference operator*() const { return *at_; }
  Cursor& operator++() {
    *read_to_ = ++at_;
    return *this;
  }
  Cursor operator++(int) {
    Cursor before = *this;
    ++*this;
    return before;
  }
  bool operator==(const Cursor& other) const { return at_ == other.at_; }

 private:
  const char* at_;
  const char** read_to_;
};

bool numberCharacter(char c) { return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E'; }

// nlohmann's message without its prefix (we name the character) and without the token it last
// read (raw bytes of any length): "invalid literal", "unexpected ','; expected '}'".
std::string parseErrorDetail(const std::string& what) {
  std::string detail = what;
  if (const std::size_t dash = detail.find(" - "); dash != std::string::npos) detail.erase(0, dash + 3);
  const std::size_t last_read = detail.find("; last read: '");
  if (last_read == std::string::npos) return detail;
  // What may follow the token: "; expected " and a token's name (nlohmann's token_type_name).
  static constexpr std::array<std::string_view, 13> kExpected = {
      "true literal", "false literal", "null literal", "string literal", "number literal", "'['", "'{'",
      "']'", "'}'", "':'", "','", "end of input", "'[', '{', or a literal"};
  for (const std::string_view name : kExpected) {
    const std::string tail = "; expected " + std::string(name);
    if (detail.size() >= tail.size() + 1 && detail.compare(detail.size() - tail.size() - 1, tail.size() + 1, "'" + tail) == 0)
      return detail.substr(0, last_read) + tail;
  }
  return detail.substr(0, last_read);
}

// One parse of the whole text: the events a reader does not override are accepted and ignored.
class Reader : public nlohmann::json_sax<Json> {
 public:
  explicit Reader(std::string_view text) : text_(text), read_to_(text.data()) {}

  // False when the text is malformed (error() says what and where) or a handler stopped it.
  bool parse() {
    nlohmann::json_sax<Json>* events = this;
    auto input = nlohmann::detail::input_adapter(Cursor(text_.data(), &read_to_), Cursor(text_.data() + text_.size(), &read_to_));
    return nlohmann::detail::parser<Json, decltype(input)>(std::move(input)).sax_parse(events, /*strict=*/true);
  }
  const std::string& error() const { return error_; }

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return true; }
  bool key(string_t&) override { return true; }
  bool end_object() override { return true; }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& e) override {
    error_ = parseErrorDetail(e.what()) + " at character " + std::to_string(position);
    return false;
  }

 protected:
  // How many characters the lexer has read: a string, a literal or a bracket ends there.
  std::size_t read() const { return static_cast<std::size_t>(read_to_ - text_.data()); }
  // Where the number just read ends: the lexer read one character past it, unless at the end.
  std::size_t numberEnd() const {
    const std::size_t end = read();
    return end > 0 && !numberCharacter(text_[end - 1]) ? end - 1 : end;
  }
  std::string_view numberText() const {
    const std::size_t end = numberEnd();
    std::size_t start = end;
    while (start > 0 && numberCharacter(text_[start - 1])) --start;
    return text_.substr(start, end - start);
  }
  void fail(std::string what) { error_ = std::move(what); }

  std::string_view text_;

 private:
  const char* read_to_;
  std::string error_;
};

class ObjectCheck final : public Reader {
 public:
  using Reader::Reader;
  bool start_object(std::size_t) override { return enter(); }
  bool end_object() override { return --depth_, true; }
  bool start_array(std::size_t) override { return enter(); }
  bool end_array() override { return --depth_, true; }

 private:
  bool enter() {
    if (++depth_ <= kMaxJsonDepth) return true;
    fail("nested more than " + std::to_string(kMaxJsonDepth) + " deep at character " + std::to_string(read()));
    return false;
  }
  int depth_ = 0;
};

class Flattener final : public Reader {
 public:
  Flattener(std::string_view text, char separator) : Reader(text), separator_(separator) {}
  std::vector<JsonLeaf> run() {
    if (!parse()) throw std::runtime_error("JSON: " + error());
    return std::move(leaves_);
  }

  bool null() override { return leaf("", true); }
  bool boolean(bool value) override { return leaf(value ? "1" : "0", false); }
  bool number_integer(number_integer_t) override { return leaf(std::string(numberText()), false); }
  bool number_unsigned(number_unsigned_t) override { return leaf(std::string(numberText()), false); }
  bool number_float(number_float_t, const string_t&) override { return leaf(std::string(numberText()), false); }
  bool string(string_t& value) override { return leaf(std::move(value), false); }
  bool key(string_t& name) override {
    member_ = std::move(name);
    return true;
  }
  bool start_object(std::size_t) override { return open(false); }
  bool start_array(std::size_t) override { return open(true); }
  bool end_object() override { return open_.pop_back(), true; }
  bool end_array() override { return open_.pop_back(), true; }

 private:
  struct Open {
    std::string key;
    bool array = false;
    std::size_t items = 0;
  };
  std::string join(const std::string& prefix, const std::string& name) const {
    return prefix.empty() ? name : prefix + separator_ + name;
  }
  // The key of the value that comes next.
  std::string next() {
    if (open_.empty()) return {};
    Open& in = open_.back();
    if (!in.array) return join(in.key, member_);
    const std::string index = std::to_string(in.items++);
    return separator_ == '.' ? in.key + "[" + index + "]" : join(in.key, index);
  }
  bool open(bool array) {
    open_.push_back({next(), array, 0});
    return true;
  }
  bool leaf(std::string text, bool is_null) {
    leaves_.push_back({next(), std::move(text), is_null});
    return true;
  }

  char separator_;
  std::vector<Open> open_;
  std::string member_;
  std::vector<JsonLeaf> leaves_;
};

// Each string value's key and its token's place in the text, for editJsonStrings.
class StringEditor final : public Reader {
 public:
  using Edit = std::function<std::optional<std::string>(const std::string&, const std::string&)>;
  StringEditor(std::string_view text, const Edit& edit) : Reader(text), edit_(edit) {}
  std::string run() {
    if (!parse()) throw std::runtime_error("JSON: " + error());
    return out_ + std::string(text_.substr(copied_));
  }

  bool null() override { return next(), true; }
  bool boolean(bool) override { return next(), true; }
  bool number_integer(number_integer_t) override { return next(), true; }
  bool number_unsigned(number_unsigned_t) override { return next(), true; }
  bool number_float(number_float_t, const string_t&) override { return next(), true; }
  bool string(string_t& value) override {
    const std::string key = next();
    std::optional<std::string> replacement = edit_(key, value);
    if (!replacement) return true;
    // The token ends where the lexer stopped; it opens at the first quote before its closing
    // one that no odd run of backslashes escapes (a quote inside a string is always escaped).
    const std::size_t end = read();
    std::size_t start = end - 1;
    while (start > 0) {
      --start;
      if (text_[start] != '"') continue;
      std::size_t slashes = 0;
      while (start > slashes && text_[start - 1 - slashes] == '\\') ++slashes;
      if (slashes % 2 == 0) break;
    }
    out_ += std::string(text_.substr(copied_, start - copied_)) + jsonQuote(*replacement);
    copied_ = end;
    return true;
  }
  bool key(string_t& name) override {
    member_ = std::move(name);
    return true;
  }
  bool start_object(std::size_t) override { return open(false); }
  bool start_array(std::size_t) override { return open(true); }
  bool end_object() override { return open_.pop_back(), true; }
  bool end_array() override { return open_.pop_back(), true; }

 private:
  struct Open {
    std::string key;
    bool array = false;
    std::size_t items = 0;
  };
  std::string next() {
    if (open_.empty()) return {};
    Open& in = open_.back();
    if (in.array) return in.key + "[" + std::to_string(in.items++) + "]";
    return in.key.empty() ? member_ : in.key + "." + member_;
  }
  bool open(bool array) {
    open_.push_back({next(), array, 0});
    return true;
  }

  const Edit& edit_;
  std::vector<Open> open_;
  std::string member_, out_;
  std::size_t copied_ = 0;
};

// The top-level object's first member named `wanted`, as a slice of the text.
class Member final : public Reader {
 public:
  Member(std::string_view text, std::string_view wanted) : Reader(text), wanted_(wanted) {}
  std::string run() { return parse() && end_ > start_ ? std::string(text_.substr(start_, end_ - start_)) : ""; }

  bool null() override { return done(read()); }
  bool boolean(bool) override { return done(read()); }
  bool number_integer(number_integer_t) override { return done(numberEnd()); }
  bool number_unsigned(number_unsigned_t) override { return done(numberEnd()); }
  bool number_float(number_float_t, const string_t&) override { return done(numberEnd()); }
  bool string(string_t&) override { return done(read()); }
  bool key(string_t& name) override {
    if (depth_ == 1 && !found_ && name == wanted_) {
      found_ = capturing_ = true;
      // The value starts after the ':' that follows the key (a text without one fails to parse).
      const std::size_t colon = text_.find(':', read());
      start_ = colon == std::string_view::npos ? text_.size() : text_.find_first_not_of(" \t\n\r", colon + 1);
    }
    return true;
  }
  bool start_object(std::size_t) override { return ++depth_, true; }
  bool start_array(std::size_t) override { return ++depth_, true; }
  bool end_object() override { return --depth_, done(read()); }
  bool end_array() override { return --depth_, done(read()); }

 private:
  // A value has ended at `end`: the wanted one when it is a member of the top-level object.
  bool done(std::size_t end) {
    if (capturing_ && depth_ == 1) end_ = end, capturing_ = false;
    return true;
  }

  std::string_view wanted_;
  int depth_ = 0;
  bool found_ = false, capturing_ = false;
  std::size_t start_ = 0, end_ = 0;
};

}  // namespace

std::string jsonObjectError(std::string_view text) {
  const std::size_t first = text.find_first_not_of(" \t\n\r");
  if (first == std::string_view::npos || text[first] != '{')
    return "expected '{' at character " + std::to_string((first == std::string_view::npos ? text.size() : first) + 1);
  ObjectCheck check(text);
  return check.parse() ? std::string() : check.error();
}

std::vector<JsonLeaf> flattenJson(std::string_view json, char separator) { return Flattener(json, separator).run(); }

std::string jsonMember(std::string_view json, std::string_view key) { return Member(json, key).run(); }

std::string editJsonStrings(std::string_view json,
                            const std::function<std::optional<std::string>(const std::string& key, const std::string& value)>& edit) {
  return StringEditor(json, edit).run();
}

}  // namespace coni
