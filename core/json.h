// JSON for metrics rows, status counters and result files, through
// nlohmann-json (Debian's nlohmann-json3-dev).
#ifndef MTQ_CORE_JSON_H_
#define MTQ_CORE_JSON_H_

#include <charconv>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mtq {

// Floats are written in their shortest decimal form (0.1f as 0.1, not as the
// double 0.10000000149011612): rows stay short and read as they were meant.
template <typename T, typename SFINAE = void>
struct JsonSerializer : nlohmann::adl_serializer<T, SFINAE> {};

template <>
struct JsonSerializer<float> {
  template <typename BasicJson>
  static void to_json(BasicJson& j, float f) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, f);
    double d = f;
    std::from_chars(buf, r.ptr, d);  // locale-independent, as to_chars
    j = d;
  }
  template <typename BasicJson>
  static void from_json(const BasicJson& j, float& f) {
    f = static_cast<float>(j.template get<double>());
  }
};

// Objects keep their keys in the order they were written. Non-finite numbers
// are written as null.
using Json =
    nlohmann::basic_json<nlohmann::ordered_map, std::vector, std::string, bool, std::int64_t,
                         std::uint64_t, double, std::allocator, JsonSerializer>;

// The text of `j` on one line; invalid UTF-8 in strings is replaced, never thrown.
inline std::string JsonText(const Json& j) {
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

// `text` parsed, or a discarded value (is_discarded()) if it is not JSON; never throws.
inline Json ParseJson(const std::string& text) { return Json::parse(text, nullptr, false); }

}  // namespace mtq

#endif  // MTQ_CORE_JSON_H_
