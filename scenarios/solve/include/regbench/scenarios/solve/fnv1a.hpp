#pragma once
// The 64-bit FNV-1a hash, fed piece by piece: h ← (h XOR byte) × 1099511628211 from the offset basis
// 14695981039346656037. What it is for here: the part of a derived seed that a method's name gives
// (method_run.hpp), and a checksum of the data a window part was solved on (window_parts.hpp), which
// guards against a part of other data, not against a forger.
#include <cstddef>
#include <cstdint>
#include <string>

namespace regbench::scenarios {

class Fnv1a {
 public:
  void add(const void* bytes, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(bytes);
    for (std::size_t k = 0; k < n; ++k) h_ = (h_ ^ p[k]) * 1099511628211ULL;
  }
  void add(const std::string& text) { add(text.data(), text.size()); }
  template <class T>
  void add_value(const T& v) {
    add(&v, sizeof v);
  }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 1469598103934665603ULL;
};

}  // namespace regbench::scenarios
