#pragma once
// The typed Q formats that qmpc's own tests, benchmarks and target builds compile: every one is
// shown bit-identical to its run-time twin (qvalue.hpp), operation by operation and over whole
// closed loops. The tool itself runs any format through the twin and needs no list.

#include <qmpc/numerics/fixed.hpp>

namespace qmpc {

template <class... Ts>
struct type_list {};

template <event_policy E>
using builtin_formats_with = type_list<
    // 32-bit words: the common split, a finer one and a coarser one
    fixed<15, 16, round_nearest, saturate, E>, fixed<7, 24, round_nearest, saturate, E>,
    fixed<23, 8, round_nearest, saturate, E>,
    // the other rounding and overflow policies
    fixed<15, 16, round_floor, saturate, E>, fixed<15, 16, round_nearest_even, saturate, E>,
    fixed<15, 16, round_nearest, wrap, E>, fixed<7, 24, round_floor, saturate, E>,
    // 16- and 64-bit words
    fixed<7, 8, round_nearest, saturate, E>, fixed<3, 12, round_nearest, saturate, E>,
    fixed<0, 15, round_floor, wrap, E>, fixed<31, 32, round_nearest, saturate, E>,
    fixed<15, 48, round_nearest, saturate, E>>;

/// The built-in formats as target code has them (no event counting).
using builtin_formats = builtin_formats_with<uncounted>;

} // namespace qmpc
