#include "json_flat.hpp"

#include <cctype>
#include <map>
#include <stdexcept>

namespace coni::study::detail {
namespace {

class Flattener {
 public:
  Flattener(std::string_view text, char separator) : text_(text), separator_(separator) {}

  std::vector<FlatValue> run() {
    skipSpace();
    value("");
    skipSpace();
    if (pos_ != text_.size()) fail("trailing characters");
    return std::move(out_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("JSON at offset " + std::to_string(pos_) + ": " + what);
  }
  void skipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string join(const std::string& prefix, const std::string& key) const {
    return prefix.empty() ? key : prefix + separator_ + key;
  }

  std::string string() {
    expect('"');
    std::string out;
    while (true) {
      if (pos_ >= text_.size()) fail("unterminated string");
      const char c = text_[pos_++];
      if (c == '"') break;
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= text_.size()) fail("unterminated escape");
      const char e = text_[pos_++];
      switch (e) {
        case 'n': out += '\n'; break;
        case 't': out += '\t'; break;
        case 'r': out += '\r'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'u': {
          if (pos_ + 4 > text_.size()) fail("short \\u escape");
          const unsigned code = std::stoul(std::string(text_.substr(pos_, 4)), nullptr, 16);
          pos_ += 4;
          if (code < 0x80) out += static_cast<char>(code);
          else if (code < 0x800) out += static_cast<char>(0xC0 | (code >> 6)), out += static_cast<char>(0x80 | (code & 0x3F));
          else out += static_cast<char>(0xE0 | (code >> 12)), out += static_cast<char>(0x80 | ((code >> 6) & 0x3F)),
               out += static_cast<char>(0x80 | (code & 0x3F));
          break;
        }
        default: out += e;
      }
    }
    return out;
  }

  void value(const std::string& key) {
    skipSpace();
    const char c = peek();
    if (c == '{') {
      ++pos_;
      skipSpace();
      if (peek() == '}') {
        ++pos_;
        return;
      }
      while (true) {
        skipSpace();
        const std::string name = string();
        skipSpace();
        expect(':');
        value(join(key, name));
        skipSpace();
        if (peek() == ',') {
          ++pos_;
          continue;
        }
        expect('}');
        return;
      }
    }
    if (c == '[') {
      ++pos_;
      skipSpace();
      if (peek() == ']') {
        ++pos_;
        return;
      }
      for (int i = 0;; ++i) {
        value(separator_ == '.' ? key + "[" + std::to_string(i) + "]" : join(key, std::to_string(i)));
        skipSpace();
        if (peek() == ',') {
          ++pos_;
          continue;
        }
        expect(']');
        return;
      }
    }
    if (c == '"') {
      out_.push_back({key, string(), false});
      return;
    }
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != ',' && text_[pos_] != '}' && text_[pos_] != ']' &&
           !std::isspace(static_cast<unsigned char>(text_[pos_])))
      ++pos_;
    const std::string token(text_.substr(start, pos_ - start));
    if (token.empty()) fail("expected a value");
    if (token == "null") out_.push_back({key, "", true});
    else if (token == "true") out_.push_back({key, "1", false});
    else if (token == "false") out_.push_back({key, "0", false});
    else {
      std::size_t used = 0;
      try {
        (void)std::stod(token, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != token.size()) fail("bad token '" + token + "'");
      out_.push_back({key, token, false});
    }
  }

  std::string_view text_;
  char separator_;
  std::size_t pos_ = 0;
  std::vector<FlatValue> out_;
};

std::string shown(const FlatValue* v) {
  if (!v) return "absent";
  if (v->is_null) return "null";
  return v->text;
}

}  // namespace

std::vector<FlatValue> flattenJson(std::string_view json, char separator) { return Flattener(json, separator).run(); }

std::string firstDifference(std::string_view there_json, std::string_view here_json) {
  const std::vector<FlatValue> there = flattenJson(there_json, '.'), here = flattenJson(here_json, '.');
  std::map<std::string, const FlatValue*> here_by_key;
  for (const FlatValue& v : here) here_by_key[v.key] = &v;
  std::map<std::string, bool> there_keys;
  for (const FlatValue& v : there) {
    there_keys[v.key] = true;
    const auto it = here_by_key.find(v.key);
    const FlatValue* other = it == here_by_key.end() ? nullptr : it->second;
    if (!other || other->text != v.text || other->is_null != v.is_null)
      return v.key + ": " + shown(&v) + " there, " + shown(other) + " here";
  }
  for (const FlatValue& v : here)
    if (!there_keys.count(v.key)) return v.key + ": absent there, " + shown(&v) + " here";
  return "";
}

}  // namespace coni::study::detail

namespace coni::study::detail {

std::string jsonMember(std::string_view json, std::string_view key) {
  std::string quoted = "\"";
  quoted += key;
  quoted += "\":";
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '{' || c == '[') ++depth;
    else if (c == '}' || c == ']') --depth;
    else if (c == '"') {
      if (depth == 1 && json.substr(i, quoted.size()) == quoted) {
        const std::size_t start = i + quoted.size();
        int inner = 0;
        bool s = false;
        for (std::size_t j = start; j < json.size(); ++j) {
          const char d = json[j];
          if (s) {
            if (d == '\\') ++j;
            else if (d == '"') s = false;
            continue;
          }
          if (d == '"') s = true;
          else if (d == '{' || d == '[') ++inner;
          else if (d == '}' || d == ']') {
            if (inner == 0) return std::string(json.substr(start, j - start));
            --inner;
          } else if (d == ',' && inner == 0) {
            return std::string(json.substr(start, j - start));
          }
        }
        return "";
      }
      in_string = true;
    }
  }
  return "";
}

}  // namespace coni::study::detail
