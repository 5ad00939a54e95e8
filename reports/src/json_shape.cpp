#include "json_shape.hpp"

#include <fmt/format.h>

#include <cmath>
#include <set>

namespace qmpc::reports::jshape {
namespace {

std::string found(const json& v) {
  switch (v.type()) {
  case json::value_t::null: return "null";
  case json::value_t::boolean: return "a boolean";
  case json::value_t::string: return "a string";
  case json::value_t::array: return "an array";
  case json::value_t::object: return "an object";
  case json::value_t::number_integer:
  case json::value_t::number_unsigned:
  case json::value_t::number_float: return "the number " + v.dump();
  default: return "something else";
  }
}

[[noreturn]] void fail(const std::string& path, const std::string& expected, const json& v) {
  throw mismatch(path, "expected " + expected + ", found " + found(v));
}

} // namespace

shape number() {
  return shape([](const json& v, const std::string& path) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(path, "a number", v);
  });
}

shape integer(std::int64_t lo, std::int64_t hi) {
  return shape([lo, hi](const json& v, const std::string& path) {
    const std::string expected = fmt::format("an integer from {} to {}", lo, hi);
    if (v.is_number_unsigned()) {
      if (v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi)) fail(path, expected, v);
      if (hi < 0) fail(path, expected, v);
      return;
    }
    if (!v.is_number_integer()) fail(path, expected, v);
    const auto i = v.get<std::int64_t>();
    if (i < lo || i > hi) fail(path, expected, v);
  });
}

shape count() {
  return shape([](const json& v, const std::string& path) {
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0))
      fail(path, "a non-negative integer", v);
  });
}

shape boolean() {
  return shape([](const json& v, const std::string& path) {
    if (!v.is_boolean()) fail(path, "true or false", v);
  });
}

shape string() {
  return shape([](const json& v, const std::string& path) {
    if (!v.is_string()) fail(path, "a string", v);
  });
}

shape one_of(std::vector<std::string> values) {
  return shape([values = std::move(values)](const json& v, const std::string& path) {
    if (v.is_string())
      for (const auto& s : values)
        if (v.get<std::string>() == s) return;
    std::string list;
    for (const auto& s : values) list += (list.empty() ? "" : ", ") + s;
    fail(path, "one of " + list, v);
  });
}

shape nullable(shape s) {
  return shape([s = std::move(s)](const json& v, const std::string& path) {
    if (!v.is_null()) s.check(v, path);
  });
}

shape array(shape element) {
  return shape([e = std::move(element)](const json& v, const std::string& path) {
    if (!v.is_array()) fail(path, "an array", v);
    for (std::size_t i = 0; i < v.size(); ++i) e.check(v[i], fmt::format("{}[{}]", path, i));
  });
}

shape array(shape element, std::size_t size) {
  return shape([e = std::move(element), size](const json& v, const std::string& path) {
    if (!v.is_array() || v.size() != size)
      fail(path, fmt::format("an array of {} elements", size), v);
    for (std::size_t i = 0; i < v.size(); ++i) e.check(v[i], fmt::format("{}[{}]", path, i));
  });
}

namespace {
shape object_of(std::vector<std::pair<std::string, shape>> fields, bool exact) {
  return shape([fields = std::move(fields), exact](const json& v, const std::string& path) {
    if (!v.is_object()) fail(path, "an object", v);
    const std::string prefix = path.empty() ? "" : path + ".";
    for (const auto& [key, s] : fields) {
      const auto it = v.find(key);
      if (it == v.end()) throw mismatch(prefix + key, "missing");
      s.check(*it, prefix + key);
    }
    if (!exact) return;
    std::set<std::string> known;
    for (const auto& field : fields) known.insert(field.first);
    for (const auto& item : v.items())
      if (known.count(item.key()) == 0)
        throw mismatch(prefix + item.key(), "not a field of this document (unexpected)");
  });
}
} // namespace

shape object(std::vector<std::pair<std::string, shape>> fields) {
  return object_of(std::move(fields), true);
}
shape object_with(std::vector<std::pair<std::string, shape>> fields) {
  return object_of(std::move(fields), false);
}

} // namespace qmpc::reports::jshape
