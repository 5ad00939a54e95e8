#pragma once
// The shape a JSON document must have, written as data and checked in full: every key present
// and no other, every value of its type (a number where a number belongs, an integer in its
// range, one of the named strings), every array element of its shape. A violation names the
// path of the field and what was expected: "scenarios[0].samples[1].index: expected an integer
// from 0 to 4, found -1".
//
// (A JSON Schema validator would do the same; the one Debian ships, valijson, pulls in Qt, Poco
// and MariaDB through its adapters, too much for the few shapes of a report part.)

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace qmpc::reports::jshape {

using json = nlohmann::json;

/// A value that does not have its shape: path() names it, what() says what was expected.
class mismatch : public std::runtime_error {
public:
  mismatch(std::string path, const std::string& expected)
      : std::runtime_error(path + ": " + expected), path_(std::move(path)) {}
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

private:
  std::string path_;
};

class shape {
public:
  using check_fn = std::function<void(const json&, const std::string&)>;
  explicit shape(check_fn f) : check_(std::make_shared<check_fn>(std::move(f))) {}
  /// Throws mismatch naming `path` (and deeper paths) when `v` does not have this shape.
  void check(const json& v, const std::string& path) const { (*check_)(v, path); }

private:
  std::shared_ptr<const check_fn> check_;
};

shape number();                                  ///< a finite number
shape integer(std::int64_t lo, std::int64_t hi); ///< an integer in [lo, hi]
shape count();                                   ///< a non-negative integer
shape boolean();
shape string();
shape one_of(std::vector<std::string> values); ///< one of these strings
shape nullable(shape s);                       ///< null, or s
shape array(shape element);
shape array(shape element, std::size_t size); ///< exactly `size` elements
/// An object with exactly these keys, each of its shape.
shape object(std::vector<std::pair<std::string, shape>> fields);
/// An object with at least these keys, each of its shape (others are not looked at).
shape object_with(std::vector<std::pair<std::string, shape>> fields);

} // namespace qmpc::reports::jshape
