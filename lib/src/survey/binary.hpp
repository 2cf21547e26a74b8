#pragma once
// Binary state of the survey stage (the score cache, a survey checkpoint):
// host-order scalars appended to a string and read back with every count
// checked against the bytes left, so that a truncated or corrupt state is an
// Error naming it, never a huge allocation; and the toolkit's one
// fingerprint (core/hash.hpp) with the points a tile's input holds. These
// files are local (a cache, a checkpoint beside the run), not an exchange
// format, so host byte order is enough.

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/hash.hpp"

namespace auvsurvey::survey::detail {

class Fingerprint : public Fnv1a {
 public:
  void add_points(const std::vector<Eigen::Vector3d>& points) {
    add(points.size());
    if (!points.empty()) bytes(points.data(), points.size() * sizeof(Eigen::Vector3d));
  }
};

inline std::uint64_t fingerprint(const std::string& bytes) { return fnv1a(bytes); }

class Bytes {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class S, int R>
  void put(const Eigen::Matrix<S, R, 1>& v) {
    for (int i = 0; i < R; ++i) put(v[i]);
  }
  // A length, then the bytes.
  void put_string(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    out_ += s;
  }
  std::string& text() { return out_; }

 private:
  std::string out_;
};

class ByteReader {
 public:
  // `what` names the state in errors ("score cache").
  ByteReader(const std::string& bytes, std::size_t offset, std::string what = "score cache")
      : bytes_(bytes), at_(offset), what_(std::move(what)) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    if (bytes_.size() - at_ < sizeof(T)) throw Error(what_ + ": truncated");
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  template <class S, int R>
  void get(Eigen::Matrix<S, R, 1>& v) {
    for (int i = 0; i < R; ++i) v[i] = get<S>();
  }
  // A count of items of `item_bytes` each that the rest of the state can hold.
  std::size_t count(std::size_t item_bytes) {
    const auto n = get<std::uint64_t>();
    if (n > (bytes_.size() - at_) / std::max<std::size_t>(item_bytes, 1)) throw Error(what_ + ": truncated");
    return static_cast<std::size_t>(n);
  }
  std::string get_string() {
    const std::size_t n = count(1);
    std::string s = bytes_.substr(at_, n);
    at_ += n;
    return s;
  }
  bool done() const { return at_ == bytes_.size(); }
  const std::string& what() const { return what_; }

 private:
  const std::string& bytes_;
  std::size_t at_;
  std::string what_;
};

}  // namespace auvsurvey::survey::detail
