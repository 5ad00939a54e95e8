#pragma once
// A qmpc::type_list as googletest's list of types for a typed suite.

#include <qmpc/numerics/builtin_formats.hpp>
#include <qmpc/numerics/fixed_events.hpp>

#include <gtest/gtest.h>

namespace qmpc::test {

template <class L>
struct to_gtest;
template <class... Ts>
struct to_gtest<type_list<Ts...>> {
  using type = ::testing::Types<Ts...>;
};

/// The built-in formats with their events counted, for typed suites that compare events.
using counted_builtins = typename to_gtest<builtin_formats_with<counted_events>>::type;

} // namespace qmpc::test
