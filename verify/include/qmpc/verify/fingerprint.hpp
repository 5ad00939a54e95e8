#pragma once
// 64-bit FNV-1a, the one hash the engine uses: of the active set after a sweep (row indices)
// and of input files (bytes), to tell whether two runs saw the same thing.

#include <cstdint>
#include <string_view>

namespace qmpc::verify {

class fnv1a {
public:
  /// Mixes one value in (a byte, or a row index).
  constexpr fnv1a& add(std::uint64_t v) noexcept {
    h_ = (h_ ^ v) * 0x100000001b3ULL;
    return *this;
  }
  constexpr fnv1a& add_bytes(std::string_view bytes) noexcept {
    for (const char c : bytes) add(static_cast<unsigned char>(c));
    return *this;
  }
  [[nodiscard]] constexpr std::uint64_t value() const noexcept { return h_; }

private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

} // namespace qmpc::verify
