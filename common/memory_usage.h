// What the solver's arrays hold, by name: `sph bench` divides it by the particles to show
// where the bytes per particle go. Each module adds its own arrays (their capacity, the
// bytes the allocator handed out for them), so the breakdown names what a user can change.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

namespace sph {

class MemoryUsage {
 public:
  // Adds `bytes` under `name` (names repeat: the bytes add up). Dotted names group:
  // "neighbours.candidates.index".
  void add(const std::string& name, std::size_t bytes) { parts_[name] += bytes; }

  // The bytes a vector holds: its capacity, and for a vector of vectors their capacities too.
  template <class T, class A>
  static std::size_t held(const std::vector<T, A>& v) {
    std::size_t bytes = v.capacity() * sizeof(T);
    if constexpr (is_vector<T>::value)
      for (const T& inner : v) bytes += held(inner);
    return bytes;
  }
  template <class T, class A>
  void add(const std::string& name, const std::vector<T, A>& v) {
    add(name, held(v));
  }

  const std::map<std::string, std::size_t>& parts() const { return parts_; }
  std::size_t total() const {
    std::size_t sum = 0;
    for (const auto& [name, bytes] : parts_) sum += bytes;
    return sum;
  }

 private:
  template <class T>
  struct is_vector : std::false_type {};
  template <class T, class A>
  struct is_vector<std::vector<T, A>> : std::true_type {};
  std::map<std::string, std::size_t> parts_;
};

}  // namespace sph
