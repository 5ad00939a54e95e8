#pragma once
// A qmpc::type_list as googletest's list of types for a typed suite.

#include <qmpc/numerics/builtin_formats.hpp>
#include <qmpc/numerics/fixed_events.hpp>

#include <gtest/gtest.h>

#include <string>

namespace qmpc::test {

template <class L>
struct to_gtest;
template <class... Ts>
struct to_gtest<type_list<Ts...>> {
  using type = ::testing::Types<Ts...>;
};

/// The built-in formats with their events counted, for typed suites that compare events.
using counted_builtins = typename to_gtest<builtin_formats_with<counted_events>>::type;

/// A typed suite's test names from the format's name (q15.16:floor -> q15_16_floor).
class format_test_names {
public:
  template <class T>
  static std::string GetName(int) {
    std::string n = T::format_name();
    for (char& c : n)
      if (c == '.' || c == ':') c = '_';
    return n;
  }
};

} // namespace qmpc::test
