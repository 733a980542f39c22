// The record files' writer (realtime/record_file.hpp documents the format) and the type traits the
// reader shares: a value of any field of a kernel record, by its C++ type, through the structs'
// field lists (NNSMC_FIELDS). For src/cpp/record_file.cpp alone (not installed).
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "nnsmc/model/generated.hpp"
#include "nnsmc/realtime/record_file.hpp"

namespace nnsmc::records {

template <class T, class = void>
struct has_fields : std::false_type {};
template <class T>
struct has_fields<T, std::void_t<decltype(Fields<T>::name)>> : std::true_type {};

template <class T>
struct is_variant : std::false_type {};
template <class... A>
struct is_variant<std::variant<A...>> : std::true_type {};

template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};

template <class T>
struct is_vector : std::false_type {};
template <class T, class A>
struct is_vector<std::vector<T, A>> : std::true_type {};

template <class T>
struct is_matrix : std::false_type {};
template <class S, int R, int C, int O, int MR, int MC>
struct is_matrix<Eigen::Matrix<S, R, C, O, MR, MC>> : std::bool_constant<std::is_same_v<S, double>> {};

template <class>
constexpr bool kNoEncoding = false;

template <class T>
struct Kind {
  using type = T;
};

// f(Kind<A>{}) for every alternative A of the variant V.
template <class V, class F, size_t... I>
void each_alternative(F&& f, std::index_sequence<I...>) {
  (f(Kind<std::variant_alternative_t<I, V>>{}), ...);
}
template <class V, class F>
void each_alternative(F&& f) {
  each_alternative<V>(std::forward<F>(f), std::make_index_sequence<std::variant_size_v<V>>{});
}

template <class A>
std::string alternative_name() {
  if constexpr (std::is_same_v<A, std::monostate>) return "None";
  else return Fields<A>::name;
}

// Where a value sits in the record, for the messages: "RunSpec.plant.friction.viscous".
class Place {
 public:
  void push(const std::string& part) { parts_.push_back(part); }
  void pop() { parts_.pop_back(); }
  std::string str() const {
    std::string out;
    for (const auto& part : parts_) out += (out.empty() || part[0] == '[' ? "" : ".") + part;
    return out;
  }

 private:
  std::vector<std::string> parts_;
};

class Writer {
 public:
  std::string bytes;

  void u8(std::uint8_t x) { bytes.push_back(static_cast<char>(x)); }
  void u32(std::uint32_t x) {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(x >> (8 * i)));
  }
  void u64(std::uint64_t x) {
    for (int i = 0; i < 8; ++i) u8(static_cast<std::uint8_t>(x >> (8 * i)));
  }
  void f64(double x) {
    std::uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    u64(bits);
  }
  void text(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    bytes += s;
  }

  template <class T>
  void value(const T& x) {
    if constexpr (std::is_same_v<T, ModelHandle>) {
      model(x);
    } else if constexpr (has_fields<T>::value) {
      u8('S');
      text(Fields<T>::name);
      std::uint32_t count = 0;
      Fields<T>::each([&](const char*, auto) { ++count; });
      u32(count);
      Fields<T>::each([&](const char* name, auto member) {
        text(name);
        place_.push(name);
        value(x.*member);
        place_.pop();
      });
    } else if constexpr (is_variant<T>::value) {
      std::visit(
          [&](const auto& alternative) {
            using A = std::decay_t<decltype(alternative)>;
            if constexpr (std::is_same_v<A, std::monostate>) {
              u8('N');
            } else {
              u8('A');
              text(Fields<A>::name);
              value(alternative);
            }
          },
          x);
    } else if constexpr (is_optional<T>::value) {
      u8('O');
      u8(x.has_value());
      if (x) value(*x);
    } else if constexpr (is_matrix<T>::value) {
      u8('M');
      u64(static_cast<std::uint64_t>(x.rows()));
      u64(static_cast<std::uint64_t>(x.cols()));
      for (Eigen::Index r = 0; r < x.rows(); ++r)
        for (Eigen::Index c = 0; c < x.cols(); ++c) f64(x(r, c));
    } else if constexpr (is_vector<T>::value) {
      u8('V');
      u64(x.size());
      for (const auto& item : x) value(static_cast<const typename T::value_type&>(item));
    } else if constexpr (std::is_same_v<T, bool>) {
      u8('b');
      u8(x ? 1 : 0);
    } else if constexpr (std::is_same_v<T, double>) {
      u8('d');
      f64(x);
    } else if constexpr (std::is_same_v<T, int>) {
      u8('i');
      u32(static_cast<std::uint32_t>(x));
    } else if constexpr (std::is_same_v<T, long>) {
      u8('l');
      u64(static_cast<std::uint64_t>(x));
    } else if constexpr (std::is_enum_v<T>) {
      u8('e');
      u64(static_cast<std::uint64_t>(static_cast<std::int64_t>(x)));
    } else {
      static_assert(kNoEncoding<T>, "record_file.hpp has no encoding for this field's type: add one");
    }
  }

 private:
  void model(const ModelHandle& m) {
    if (!m) throw std::invalid_argument(place_.str() + " holds no model, which a record file cannot write");
    const auto seen = models_.find(m.get());
    if (seen != models_.end()) {
      u8('R');
      u32(seen->second);
      return;
    }
    models_.emplace(m.get(), static_cast<std::uint32_t>(models_.size()));
    u8('H');
    text(m->text);
    u8(m->generated != nullptr);
    if (m->generated) {
      text(m->generated->path());
      text(m->generated->key());
    }
  }

  Place place_;
  std::map<const RobotModel*, std::uint32_t> models_;
};

}  // namespace nnsmc::records
