#pragma once
// The one checksum and fingerprint of the toolkit's own files: 64-bit
// FNV-1a. Cache files end in it (io/cache_file.hpp), a survey checkpoint's
// parts carry it, and the score cache keys its tiles with it. It catches a
// damaged file (a flipped bit, a torn write, a lost line), not a forged one,
// and gives the same value on every run and machine of one byte order.

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>

namespace auvsurvey {

class Fnv1a {
 public:
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) hash_ = (hash_ ^ p[i]) * 0x100000001b3ULL;
  }
  // The value's bytes as they lie in memory (host order).
  template <class T>
  void add(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&v, sizeof v);
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

inline std::uint64_t fnv1a(std::string_view bytes) {
  Fnv1a f;
  f.bytes(bytes.data(), bytes.size());
  return f.value();
}

}  // namespace auvsurvey
