// A minimal JSON object writer for metrics rows and status counters (flat
// objects of numbers, strings, booleans and nested raw JSON).
#ifndef MTQ_CORE_JSON_H_
#define MTQ_CORE_JSON_H_

#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace mtq {

std::string JsonEscape(const std::string& s);

class JsonObject {
 public:
  template <typename T>
  JsonObject& Add(const std::string& key, T value) {
    Key(key);
    if constexpr (std::is_same_v<T, bool>) {
      body_ << (value ? "true" : "false");
    } else if constexpr (std::is_floating_point_v<T>) {
      if (std::isfinite(value)) {
        body_.precision(7);
        body_ << value;
      } else {
        body_ << "null";
      }
    } else if constexpr (std::is_integral_v<T>) {
      body_ << value;
    } else {
      body_ << '"' << JsonEscape(std::string(value)) << '"';
    }
    return *this;
  }
  JsonObject& AddRaw(const std::string& key, const std::string& json) {
    Key(key);
    body_ << json;
    return *this;
  }
  template <typename T>
  JsonObject& AddArray(const std::string& key, const std::vector<T>& values) {
    Key(key);
    body_ << '[';
    for (size_t i = 0; i < values.size(); ++i) {
      if (i) body_ << ',';
      if (std::isfinite(static_cast<double>(values[i])))
        body_ << values[i];
      else
        body_ << "null";
    }
    body_ << ']';
    return *this;
  }
  std::string str() const { return "{" + body_.str() + "}"; }

 private:
  void Key(const std::string& key) {
    if (!first_) body_ << ',';
    first_ = false;
    body_ << '"' << JsonEscape(key) << "\":";
  }
  std::ostringstream body_;
  bool first_ = true;
};

inline std::string JsonEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out;
}

}  // namespace mtq

#endif  // MTQ_CORE_JSON_H_
