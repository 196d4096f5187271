#include "json_check.hpp"

#include <cstddef>

namespace coni::playback {
namespace {

class Checker {
 public:
  explicit Checker(std::string_view text) : s_(text) {}

  std::string run() {
    space();
    if (peek() != '{') return fail("expected '{'");
    if (!value(0)) return error_;
    space();
    if (i_ != s_.size()) return fail("text after the object");
    return {};
  }

 private:
  static constexpr int kMaxDepth = 64;
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
  }
  std::string fail(const char* what) {
    error_ = std::string(what) + " at character " + std::to_string(i_ + 1);
    return error_;
  }
  bool bad(const char* what) {
    fail(what);
    return false;
  }
  bool literal(std::string_view word) {
    if (s_.substr(i_, word.size()) != word) return bad("unknown literal");
    i_ += word.size();
    return true;
  }
  bool digits() {
    const std::size_t start = i_;
    while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') ++i_;
    return i_ > start || bad("expected a digit");
  }
  bool number() {
    if (peek() == '-') ++i_;
    if (peek() == '0') ++i_;
    else if (!digits()) return false;
    if (peek() == '.' && !(++i_, digits())) return false;
    if (peek() == 'e' || peek() == 'E') {
      ++i_;
      if (peek() == '+' || peek() == '-') ++i_;
      if (!digits()) return false;
    }
    return true;
  }
  bool string() {
    ++i_;  // the opening quote
    while (i_ < s_.size()) {
      const unsigned char c = static_cast<unsigned char>(s_[i_]);
      if (c == '"') return ++i_, true;
      if (c < 0x20) return bad("control character in a string");
      if (c == '\\') {
        ++i_;
        const char e = peek();
        if (e == 'u') {
          for (int k = 1; k <= 4; ++k) {
            const char h = i_ + k < s_.size() ? s_[i_ + k] : '\0';
            if (!((h >= '0' && h <= '9') || (h >= 'a' && h <= 'f') || (h >= 'A' && h <= 'F'))) return bad("bad \\u escape");
          }
          i_ += 4;
        } else if (std::string_view("\"\\/bfnrt").find(e) == std::string_view::npos || e == '\0') {
          return bad("bad escape");
        }
      }
      ++i_;
    }
    return bad("unterminated string");
  }
  bool value(int depth) {
    if (depth > kMaxDepth) return bad("nested too deeply");
    space();
    const char c = peek();
    if (c == '{' || c == '[') {
      const char close = c == '{' ? '}' : ']';
      ++i_;
      space();
      if (peek() == close) return ++i_, true;
      while (true) {
        space();
        if (c == '{') {
          if (peek() != '"') return bad("expected a key");
          if (!string()) return false;
          space();
          if (peek() != ':') return bad("expected ':'");
          ++i_;
        }
        if (!value(depth + 1)) return false;
        space();
        if (peek() == ',') {
          ++i_;
          continue;
        }
        if (peek() == close) return ++i_, true;
        return bad(c == '{' ? "expected ',' or '}'" : "expected ',' or ']'");
      }
    }
    if (c == '"') return string();
    if (c == 't') return literal("true");
    if (c == 'f') return literal("false");
    if (c == 'n') return literal("null");
    if (c == '-' || (c >= '0' && c <= '9')) return number();
    return bad("expected a value");
  }

  std::string_view s_;
  std::size_t i_ = 0;
  std::string error_;
};

}  // namespace

std::string jsonObjectError(std::string_view text) { return Checker(text).run(); }

}  // namespace coni::playback
