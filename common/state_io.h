// The binary archive of checkpoints (`sph run --checkpoint-every`, `sph resume`): every
// module writes and reads its state through one function of its fields, so what is saved and
// what is restored cannot drift apart. Numbers are stored as their bytes (a checkpoint is
// resumed on the machine kind that wrote it), each vector with its length.
//
//   template <class Archive> void state_fields(Archive& a, MyState& s) { a(s.x); a(s.list); }
//
// StateWriter calls it with the object to save (it only reads it), StateReader with the
// object to fill. Arithmetic values, enums and fixed-size Eigen matrices are written as raw
// bytes; std::string, std::vector, std::pair, std::map and std::optional element by element
// (vectors of raw values in one block); any other type needs its own state_fields.
#pragma once

#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "common/types.h"

namespace sph {

namespace state_detail {
template <class T>
struct is_eigen_fixed : std::false_type {};
template <class S, int R, int C, int O, int MR, int MC>
struct is_eigen_fixed<Eigen::Matrix<S, R, C, O, MR, MC>> : std::bool_constant<(R > 0 && C > 0)> {};
// Stored as their bytes: values without pointers or padding.
template <class T>
constexpr bool is_raw = std::is_arithmetic_v<T> || std::is_enum_v<T> || is_eigen_fixed<T>::value;
}  // namespace state_detail

// A checkpoint that cannot be read: truncated, from another version, or not a checkpoint.
struct StateError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class StateWriter {
 public:
  template <class T>
  void operator()(const T& value) {
    using U = std::remove_cv_t<T>;
    if constexpr (state_detail::is_raw<U>) {
      bytes(&value, sizeof(U));
    } else if constexpr (std::is_same_v<U, std::string>) {
      size(value.size());
      bytes(value.data(), value.size());
    } else {
      state_fields(*this, const_cast<U&>(value));  // a writer only reads
    }
  }
  template <class T, class A>
  void operator()(const std::vector<T, A>& v) {
    size(v.size());
    if constexpr (state_detail::is_raw<T>)
      bytes(v.data(), v.size() * sizeof(T));
    else
      for (const auto& x : v) (*this)(x);
  }
  template <class A, class B>
  void operator()(const std::pair<A, B>& p) {
    (*this)(p.first);
    (*this)(p.second);
  }
  template <class K, class V>
  void operator()(const std::map<K, V>& m) {
    size(m.size());
    for (const auto& [k, v] : m) {
      (*this)(k);
      (*this)(v);
    }
  }
  template <class T>
  void operator()(const std::optional<T>& o) {
    (*this)(static_cast<std::uint8_t>(o.has_value()));
    if (o) (*this)(*o);
  }
  // A named section: the reader checks the name, so a module reading the wrong part of the
  // file fails with a clear message instead of misreading numbers.
  void section(const std::string& name) { (*this)(name); }

  const std::string& data() const { return out_; }

 private:
  void size(std::size_t n) { bytes(&n, sizeof n); }
  void bytes(const void* p, std::size_t n) { out_.append(static_cast<const char*>(p), n); }
  std::string out_;
};

class StateReader {
 public:
  // `what` names the file in error messages.
  StateReader(std::string data, std::string what) : in_(std::move(data)), what_(std::move(what)) {}

  template <class T>
  void operator()(T& value) {
    if constexpr (state_detail::is_raw<T>) {
      bytes(&value, sizeof(T));
    } else if constexpr (std::is_same_v<T, std::string>) {
      value.resize(size(1));
      bytes(value.data(), value.size());
    } else {
      state_fields(*this, value);
    }
  }
  template <class T, class A>
  void operator()(std::vector<T, A>& v) {
    if constexpr (state_detail::is_raw<T>) {
      v.resize(size(sizeof(T)));
      bytes(v.data(), v.size() * sizeof(T));
    } else {
      // Element by element: a damaged count runs out of bytes (an error) before it can
      // allocate more than the file holds.
      const std::size_t n = size(1);
      v.clear();
      for (std::size_t k = 0; k < n; ++k) {
        T x{};
        (*this)(x);
        v.push_back(std::move(x));
      }
    }
  }
  template <class A, class B>
  void operator()(std::pair<A, B>& p) {
    (*this)(p.first);
    (*this)(p.second);
  }
  template <class K, class V>
  void operator()(std::map<K, V>& m) {
    m.clear();
    const std::size_t n = size(1);
    for (std::size_t k = 0; k < n; ++k) {
      K key;
      (*this)(key);
      (*this)(m[key]);
    }
  }
  template <class T>
  void operator()(std::optional<T>& o) {
    std::uint8_t has = 0;
    (*this)(has);
    if (has) {
      o.emplace();
      (*this)(*o);
    } else {
      o.reset();
    }
  }
  void section(const std::string& name) {
    std::string found;
    (*this)(found);
    if (found != name) throw StateError(what_ + ": expected the section '" + name + "', found '" + found + "'");
  }
  bool at_end() const { return pos_ == in_.size(); }

 private:
  // A count of elements of `element_size` bytes each, refused when the rest of the file
  // cannot hold them (a damaged count must not allocate gigabytes).
  std::size_t size(std::size_t element_size) {
    std::size_t n = 0;
    bytes(&n, sizeof n);
    if (n > (in_.size() - pos_) / element_size) throw StateError(what_ + ": damaged (a count past the end of the file)");
    return n;
  }
  void bytes(void* p, std::size_t n) {
    if (n > in_.size() - pos_) throw StateError(what_ + ": truncated");
    if (n) std::memcpy(p, in_.data() + pos_, n);
    pos_ += n;
  }
  std::string in_;
  std::string what_;
  std::size_t pos_ = 0;
};

}  // namespace sph
