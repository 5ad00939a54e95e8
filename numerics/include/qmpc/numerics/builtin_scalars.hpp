#pragma once
// The scalar types compiled into the qmpc tools, chosen at run time by name. fixed<I, F> itself
// takes any I and F up to 64-bit storage; a program that needs another format adds its type to
// its own list and calls visit_scalar with it.

#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/numerics/scalar_traits.hpp>

#include <string>
#include <vector>

namespace qmpc {

template <class... Ts>
struct type_list {};

using builtin_scalars =
    type_list<double, float, Eigen::half, Eigen::bfloat16, reference,
              // 32-bit words, fraction bits from 8 to 28 (the precision sweep)
              fixed<23, 8>, fixed<19, 12>, fixed<17, 14>, fixed<15, 16>, fixed<13, 18>,
              fixed<11, 20>, fixed<9, 22>, fixed<7, 24>, fixed<5, 26>, fixed<3, 28>,
              // the other rounding and overflow policies
              fixed<15, 16, round_floor>, fixed<15, 16, round_nearest_even>,
              fixed<15, 16, round_nearest, wrap>, fixed<7, 24, round_floor>,
              // 16- and 64-bit words
              fixed<7, 8>, fixed<3, 12>, fixed<31, 32>, fixed<15, 48>>;

namespace detail {
template <class Visitor, class... Ts>
bool visit_by_name(const std::string& name, Visitor& visitor, type_list<Ts...>) {
  return ((scalar_traits<Ts>::name() == name ? (visitor.template operator()<Ts>(), true) : false) ||
          ...);
}
template <class... Ts>
std::vector<std::string> names_of(type_list<Ts...>) {
  return {scalar_traits<Ts>::name()...};
}
} // namespace detail

/// The canonical names of a type list's scalars, in list order.
template <class List = builtin_scalars>
std::vector<std::string> scalar_names() {
  return detail::names_of(List{});
}

/// Calls visitor.template operator()<T>() for the scalar type T named `name` (any accepted
/// spelling). Throws scalar_name_error for an invalid name, or for a valid format not in List.
template <class List = builtin_scalars, class Visitor>
void visit_scalar(const std::string& name, Visitor&& visitor) {
  const std::string canonical = parse_scalar_name(name).canonical_name();
  if (detail::visit_by_name(canonical, visitor, List{})) return;
  std::string known;
  for (const auto& n : scalar_names<List>()) known += (known.empty() ? "" : ", ") + n;
  throw scalar_name_error("'" + printable(name) +
                          "' is a valid format but is not built into this program; " +
                          "built-in scalars: " + known);
}

} // namespace qmpc
