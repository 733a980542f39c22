// The record files' reader (realtime/record_file.hpp documents the format): every tag, struct name,
// field name and size checked, each error naming the file and the value's place in the record. For
// src/cpp/record_file.cpp alone (not installed).
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "record_file/record_writer.hpp"

namespace nnsmc::records {

class Reader {
 public:
  Reader(std::string bytes, std::string file, std::vector<std::string>* notes)
      : bytes_(std::move(bytes)), file_(std::move(file)), notes_(notes) {}

  [[noreturn]] void fail(const std::string& what) const {
    const std::string where = place_.str();
    throw std::invalid_argument(file_ + ": " + (where.empty() ? "" : where + ": ") + what);
  }

  std::uint8_t u8() {
    need(1);
    return static_cast<std::uint8_t>(bytes_[position_++]);
  }
  std::uint32_t u32() {
    std::uint32_t x = 0;
    for (int i = 0; i < 4; ++i) x |= static_cast<std::uint32_t>(u8()) << (8 * i);
    return x;
  }
  std::uint64_t u64() {
    std::uint64_t x = 0;
    for (int i = 0; i < 8; ++i) x |= static_cast<std::uint64_t>(u8()) << (8 * i);
    return x;
  }
  double f64() {
    const std::uint64_t bits = u64();
    double x;
    std::memcpy(&x, &bits, sizeof x);
    return x;
  }
  std::string text() {
    const std::uint32_t n = u32();
    need(n);
    std::string s = bytes_.substr(position_, n);
    position_ += n;
    return s;
  }
  std::string raw(size_t n) {
    need(n);
    std::string s = bytes_.substr(position_, n);
    position_ += n;
    return s;
  }
  bool at_end() const { return position_ == bytes_.size(); }

  void tag(char expected, const char* what) {
    const char found = static_cast<char>(u8());
    if (found != expected) fail_tag(found, what);
  }

  // The record at the file's root, its messages' places starting with its name.
  template <class T>
  void root(T& x) {
    place_.push(Fields<T>::name);
    value(x);
    place_.pop();
  }

  template <class T>
  void value(T& x) {
    if constexpr (std::is_same_v<T, ModelHandle>) {
      x = model();
    } else if constexpr (has_fields<T>::value) {
      record(x);
    } else if constexpr (is_variant<T>::value) {
      alternative(x);
    } else if constexpr (is_optional<T>::value) {
      tag('O', "an optional value");
      if (flag()) {
        typename T::value_type inner{};
        value(inner);
        x = std::move(inner);
      } else {
        x.reset();
      }
    } else if constexpr (is_matrix<T>::value) {
      tag('M', "a matrix");
      const std::uint64_t rows = u64(), cols = u64();
      if ((T::RowsAtCompileTime != Eigen::Dynamic && rows != static_cast<std::uint64_t>(T::RowsAtCompileTime)) ||
          (T::ColsAtCompileTime != Eigen::Dynamic && cols != static_cast<std::uint64_t>(T::ColsAtCompileTime)))
        fail("a " + std::to_string(rows) + " x " + std::to_string(cols) + " matrix, where the struct's is " +
             std::to_string(T::RowsAtCompileTime) + " x " + std::to_string(T::ColsAtCompileTime) +
             " (-1: any)");
      if (cols != 0 && rows > (bytes_.size() - position_) / 8 / cols) fail("the file ends early (truncated?)");
      x.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
      for (Eigen::Index r = 0; r < x.rows(); ++r)
        for (Eigen::Index c = 0; c < x.cols(); ++c) x(r, c) = f64();
    } else if constexpr (is_vector<T>::value) {
      tag('V', "a list");
      const std::uint64_t count = u64();
      if (count > bytes_.size() - position_) fail("the file ends early (truncated?)");
      x.assign(static_cast<size_t>(count), typename T::value_type{});
      for (size_t i = 0; i < x.size(); ++i) {
        place_.push("[" + std::to_string(i) + "]");
        value(x[i]);
        place_.pop();
      }
    } else if constexpr (std::is_same_v<T, bool>) {
      tag('b', "a bool");
      x = flag();
    } else if constexpr (std::is_same_v<T, double>) {
      tag('d', "a double");
      x = f64();
    } else if constexpr (std::is_same_v<T, int>) {
      tag('i', "an int");
      x = static_cast<int>(static_cast<std::int32_t>(u32()));
    } else if constexpr (std::is_same_v<T, long>) {
      tag('l', "a long");
      x = static_cast<long>(static_cast<std::int64_t>(u64()));
    } else if constexpr (std::is_enum_v<T>) {
      tag('e', "an enum");
      x = static_cast<T>(static_cast<std::int64_t>(u64()));
    } else {
      static_assert(kNoEncoding<T>, "record_file.hpp has no encoding for this field's type: add one");
    }
  }

  // Every model of the record evaluates by what the file says it did (its generated library, when
  // that loads), so a record may have to follow: RunSpec.dynamics (adjust_dynamics below).
  bool lost_a_library() const { return lost_library_; }
  void note(const std::string& line) {
    if (notes_ != nullptr) notes_->push_back(line);
  }

 private:
  void need(size_t n) {
    if (bytes_.size() - position_ < n) fail("the file ends early (truncated?)");
  }

  bool flag() {
    const std::uint8_t b = u8();
    if (b > 1) fail("a flag of value " + std::to_string(b) + ", where 0 or 1 belongs");
    return b == 1;
  }

  [[noreturn]] void fail_tag(char found, const char* what) const {
    const std::string shown = (found >= 32 && found < 127) ? std::string("'") + found + "'"
                                                            : "byte " + std::to_string(static_cast<unsigned char>(found));
    fail(std::string("expected ") + what + ", found the tag " + shown + " (a damaged file, or one of another format)");
  }

  template <class T>
  void record(T& x) {
    tag('S', "a struct");
    const std::string name = text();
    if (name != Fields<T>::name) fail("holds a " + name + ", where a " + Fields<T>::name + " belongs");
    const std::uint32_t count = u32();
    std::vector<std::string> expected;
    Fields<T>::each([&](const char* field, auto) { expected.emplace_back(field); });
    std::uint32_t i = 0;
    Fields<T>::each([&](const char* field, auto member) {
      if (i == count) fail("has no field '" + std::string(field) + "' of " + name + missing_advice());
      const std::string found = text();
      if (found != field) {
        bool known = false;
        for (const auto& e : expected) known = known || e == found;
        if (known) fail("has no field '" + std::string(field) + "' of " + name + missing_advice());
        fail("has a field '" + found + "', which " + name + " does not have" + missing_advice());
      }
      place_.push(field);
      value(x.*member);
      place_.pop();
      ++i;
    });
    if (count > expected.size()) {
      const std::string extra = text();
      fail("has a field '" + extra + "', which " + name + " does not have" + missing_advice());
    }
  }

  static std::string missing_advice() {
    return " (a file of another build of nnsmc-pin: export it again with this one)";
  }

  template <class V>
  void alternative(V& x) {
    const char found = static_cast<char>(u8());
    std::string names;
    each_alternative<V>([&](auto kind) {
      using A = typename decltype(kind)::type;
      names += (names.empty() ? "" : ", ") + alternative_name<A>();
    });
    if (found == 'N') {
      bool done = false;
      each_alternative<V>([&](auto kind) {
        using A = typename decltype(kind)::type;
        if constexpr (std::is_same_v<A, std::monostate>) {
          x = std::monostate{};
          done = true;
        }
      });
      if (!done) fail("holds no value, where one of " + names + " belongs");
      return;
    }
    if (found != 'A') fail_tag(found, "a variant's alternative");
    const std::string name = text();
    bool done = false;
    each_alternative<V>([&](auto kind) {
      using A = typename decltype(kind)::type;
      if constexpr (!std::is_same_v<A, std::monostate>) {
        if (!done && name == Fields<A>::name) {
          A alternative{};
          value(alternative);
          x = std::move(alternative);
          done = true;
        }
      }
    });
    if (!done) fail("holds a " + name + ", which is none of " + names + missing_advice());
  }

  ModelHandle model() {
    const char found = static_cast<char>(u8());
    if (found == 'R') {
      const std::uint32_t index = u32();
      if (index >= models_.size()) fail("refers to model " + std::to_string(index) + " of " +
                                        std::to_string(models_.size()) + " read so far");
      return models_[index];
    }
    if (found != 'H') fail_tag(found, "a model");
    const std::string source = text();
    ModelHandle m;
    try {
      m = std::make_shared<RobotModel>(source);
    } catch (const std::exception& e) {
      fail(std::string("holds a model that Pinocchio cannot read (") + e.what() + ")");
    }
    if (flag()) {
      const std::string path = text(), key = text();
      try {
        auto& library = libraries_[path];
        if (!library) library = std::make_shared<const GeneratedLibrary>(path, key);
        m->use_generated(library);
      } catch (const std::exception& e) {
        libraries_.erase(path);
        lost_library_ = true;
        note(place_.str() + ": the generated library " + path + " does not load (" + e.what() +
             "); this model evaluates by Pinocchio's algorithms");
      }
    }
    models_.push_back(m);
    return m;
  }

  std::string bytes_;
  size_t position_ = 0;
  std::string file_;
  std::vector<std::string>* notes_;
  Place place_;
  std::vector<ModelHandle> models_;
  std::map<std::string, std::shared_ptr<const GeneratedLibrary>> libraries_;
  bool lost_library_ = false;
};

}  // namespace nnsmc::records
