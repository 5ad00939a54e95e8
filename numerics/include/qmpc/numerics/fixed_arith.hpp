#pragma once
// The integer primitives of Q-format arithmetic, shared by the typed fixed<I, F, ...> (target
// code) and its run-time twin qvalue (host analysis of any format): rounding shifts and
// divisions per rounding policy, two's-complement wrap to a bit width, integer square root, and
// conversion of a raw value to double. Each works in whatever integer type it is given; nothing
// here can overflow a signed type.

#include <bit>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <type_traits>

namespace qmpc {

#if defined(__SIZEOF_INT128__)
__extension__ using int128 = __int128;
__extension__ using uint128 = unsigned __int128;
#define QMPC_HAS_INT128 1
#endif

struct round_floor;
struct round_nearest;
struct round_nearest_even;

namespace detail {

/// An integral floating value v with |v| <= 2^33, as int64, exactly. It goes through double,
/// which holds such a value exactly, so that a multiprecision value converts without the
/// temporary that its own integer conversion allocates (MPFR's mpfr_get_si does).
template <class Fl>
constexpr std::int64_t small_integer_to_int64(const Fl& v) {
  return static_cast<std::int64_t>(static_cast<double>(v));
}

/// The integer type twice as wide as a storage type (exact products, shifted dividends).
template <class S>
struct wider;
template <>
struct wider<std::int16_t> {
  using type = std::int32_t;
};
template <>
struct wider<std::int32_t> {
  using type = std::int64_t;
};
#if defined(QMPC_HAS_INT128)
template <>
struct wider<std::int64_t> {
  using type = int128;
};
inline constexpr bool has_int128 = true;
#else
inline constexpr bool has_int128 = false; // 64-bit storage is host-only (fixed.hpp says so)
#endif
template <class S>
using wider_t = typename wider<S>::type;

/// a * b, exact, from four 16 x 16 -> 32 products in 32-bit arithmetic: a = ah 2^16 + al with al
/// in [0, 2^16) (b likewise), a b = ah bh 2^32 + (ah bl + al bh) 2^16 + al bl, each partial
/// product within 32 bits, the middle ones split between the two words with their carries. What
/// a target without a long multiply (ARMv6-M: Cortex-M0, M0+) computes in place of a call to the
/// 64 x 64 multiply helper, __aeabi_lmul; tested against the 64-bit product on the host.
#if defined(__ARM_ARCH_6M__)
__attribute__((noinline)) // one copy: inlined into the sweeps it made them spill registers
#endif
constexpr std::int64_t
mul_by_halves(std::int32_t a, std::int32_t b) noexcept {
  const std::int32_t ah = a >> 16; // arithmetic (C++20)
  const std::int32_t bh = b >> 16;
  const std::uint32_t al = static_cast<std::uint32_t>(a) & 0xFFFFU;
  const std::uint32_t bl = static_cast<std::uint32_t>(b) & 0xFFFFU;
  const std::uint32_t low = al * bl;
  const std::int32_t mid_a = ah * static_cast<std::int32_t>(bl);
  const std::int32_t mid_b = static_cast<std::int32_t>(al) * bh;
  const std::uint32_t part_a = static_cast<std::uint32_t>(mid_a) << 16;
  const std::uint32_t part_b = static_cast<std::uint32_t>(mid_b) << 16;
  const std::uint32_t sum = low + part_a;
  const std::uint32_t bottom = sum + part_b;
  const std::uint32_t carries =
      static_cast<std::uint32_t>(sum < part_a) + static_cast<std::uint32_t>(bottom < part_b);
  const std::uint32_t top = static_cast<std::uint32_t>(ah * bh) +
                            static_cast<std::uint32_t>(mid_a >> 16) +
                            static_cast<std::uint32_t>(mid_b >> 16) + carries;
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(top) << 32) | bottom);
}

/// a * b in twice the storage's width, exact.
template <class S>
constexpr wider_t<S> mul_wide(S a, S b) noexcept {
#if defined(__ARM_ARCH_6M__)
  if constexpr (std::is_same_v<S, std::int32_t>) return mul_by_halves(a, b);
#endif
  return static_cast<wider_t<S>>(static_cast<wider_t<S>>(a) * static_cast<wider_t<S>>(b));
}

/// The unsigned type of the same width (__int128 is not integral for the standard library in
/// strict C++20 mode, so std::make_unsigned cannot be used).
template <class W>
struct unsigned_of;
template <>
struct unsigned_of<std::int16_t> {
  using type = std::uint16_t;
};
template <>
struct unsigned_of<std::int32_t> {
  using type = std::uint32_t;
};
template <>
struct unsigned_of<std::int64_t> {
  using type = std::uint64_t;
};
#if defined(QMPC_HAS_INT128)
template <>
struct unsigned_of<int128> {
  using type = uint128;
};
#endif
template <class W>
using unsigned_t = typename unsigned_of<W>::type;

template <class W>
inline constexpr int bits_of = static_cast<int>(8 * sizeof(W));

/// v / 2^s rounded per R, for 0 <= s < bits of W. Right shift of a negative value is arithmetic
/// (C++20); the remainder is taken in unsigned arithmetic.
template <class R, class W>
constexpr W round_shift(W v, int s) noexcept {
  if (s <= 0) return v;
  const W q = static_cast<W>(v >> s);
  if constexpr (std::same_as<R, round_floor>) {
    return q;
  } else {
    using U = unsigned_t<W>;
    const U rem = static_cast<U>(static_cast<U>(v) & static_cast<U>((static_cast<U>(1) << s) - 1));
    const U half = static_cast<U>(static_cast<U>(1) << (s - 1));
    if constexpr (std::same_as<R, round_nearest>) {
      return rem >= half ? static_cast<W>(q + 1) : q;
    } else {
      const bool up = rem > half || (rem == half && (q & 1) != 0);
      return up ? static_cast<W>(q + 1) : q;
    }
  }
}

/// n / d rounded per R, for d != 0; n and d leave headroom for negation and doubling.
template <class R, class W>
constexpr W round_div(W n, W d) noexcept {
  if (d < 0) {
    n = static_cast<W>(-n);
    d = static_cast<W>(-d);
  }
  W q = static_cast<W>(n / d);
  W r = static_cast<W>(n % d);
  if (r < 0) { // make q the floor and r the non-negative remainder
    q = static_cast<W>(q - 1);
    r = static_cast<W>(r + d);
  }
  if constexpr (std::same_as<R, round_floor>) {
    return q;
  } else if constexpr (std::same_as<R, round_nearest>) {
    return static_cast<W>(2 * r) >= d ? static_cast<W>(q + 1) : q;
  } else {
    const W twice = static_cast<W>(2 * r);
    const bool up = twice > d || (twice == d && (q & 1) != 0);
    return up ? static_cast<W>(q + 1) : q;
  }
}

/// v reduced modulo 2^bits into [-2^(bits-1), 2^(bits-1) - 1], for 1 <= bits <= bits of W:
/// the low bits, sign-extended (unsigned-to-signed conversion and arithmetic right shift are
/// exact in C++20).
template <class W>
constexpr W wrap_to_bits(W v, int bits) noexcept {
  using U = unsigned_t<W>;
  const int k = bits_of<W> - bits;
  const U low = static_cast<U>(static_cast<U>(v) << k);
  return static_cast<W>(static_cast<W>(low) >> k);
}

/// Whether the integer x lies in [-2^I, 2^I - 1]: x 2^F fits a format with I integer bits.
template <std::integral Int>
constexpr bool integer_fits(Int x, int I) noexcept {
  if constexpr (std::is_signed_v<Int>) {
    const auto v = static_cast<std::int64_t>(x);
    return I >= 63 || (v >= -(std::int64_t{1} << I) && v < (std::int64_t{1} << I));
  } else {
    return I >= 64 || static_cast<std::uint64_t>(x) < (std::uint64_t{1} << I);
  }
}

/// Bit width of an unsigned value of any supported width.
template <class U>
constexpr int bit_width_of(U x) noexcept {
  if constexpr (sizeof(U) <= sizeof(std::uint64_t)) {
    return static_cast<int>(std::bit_width(static_cast<std::uint64_t>(x)));
  } else {
    const auto hi = static_cast<std::uint64_t>(x >> 64);
    return hi != 0 ? 64 + static_cast<int>(std::bit_width(hi))
                   : static_cast<int>(std::bit_width(static_cast<std::uint64_t>(x)));
  }
}

/// floor(sqrt(x)), digit by digit.
template <class U>
constexpr U isqrt(U x) noexcept {
  if (x == 0) return 0;
  U bit = static_cast<U>(static_cast<U>(1) << ((bit_width_of(x) - 1) & ~1)); // largest 4^k <= x
  U r = 0;
  while (bit != 0) {
    if (x >= static_cast<U>(r + bit)) {
      x = static_cast<U>(x - (r + bit));
      r = static_cast<U>((r >> 1) + bit);
    } else {
      r = static_cast<U>(r >> 1);
    }
    bit = static_cast<U>(bit >> 2);
  }
  return r;
}

/// raw 2^-f as a double: exact when raw has at most 53 significant bits, otherwise rounded to
/// 53 bits per R.
template <class R>
double raw_to_double(std::int64_t v, int f) noexcept {
  const std::uint64_t mag = v < 0 ? static_cast<std::uint64_t>(0) - static_cast<std::uint64_t>(v)
                                  : static_cast<std::uint64_t>(v);
  const int width = static_cast<int>(std::bit_width(mag));
  if (width <= 53) return std::ldexp(static_cast<double>(v), -f);
  const int s = width - 53;
  const std::int64_t m = round_shift<R>(v, s); // at most 54 bits
  return std::ldexp(static_cast<double>(m), s - f);
}

/// An exact wide raw value times 2^-f, as a double (for messages about a value that did not fit).
template <class W>
double wide_to_double(W v, int f) noexcept {
  return std::ldexp(static_cast<double>(v), -f);
}

} // namespace detail
} // namespace qmpc
