// The record files' unit (realtime/record_file.hpp): a writer and a reader that walk the structs'
// field lists (NNSMC_FIELDS), and their instantiations for the records a file may hold.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "nnsmc/model/generated.hpp"
#include "nnsmc/realtime/record_file.hpp"

namespace nnsmc {

namespace {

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

// A record whose generated library did not load evaluates every model by Pinocchio's algorithms
// (the kernel checks that a run's or a step's models agree with its dynamics field).
void to_pinocchio(RigidBodyTerms& dynamics, std::initializer_list<ModelHandle> models, Reader& reader,
                  const char* kind) {
  if (!reader.lost_a_library() || dynamics != RigidBodyTerms::GENERATED) return;
  for (const ModelHandle& m : models)  // the reader's own models
    if (m) m->generated = nullptr;
  dynamics = RigidBodyTerms::PINOCCHIO;
  reader.note(std::string(kind) + ".dynamics: PINOCCHIO, as its models now evaluate");
}

void adjust(RunSpec& spec, Reader& reader) {
  to_pinocchio(spec.dynamics, {spec.plant.robot, spec.controller.nominal}, reader, "RunSpec");
}

void adjust(ControllerStepSpec& spec, Reader& reader) {
  to_pinocchio(spec.dynamics, {spec.controller.nominal}, reader, "ControllerStepSpec");
}


std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open the record file " + path + ": " + std::strerror(errno));
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The header: magic, version, kind.
std::string read_header(Reader& reader) {
  if (reader.raw(8) != std::string(kRecordMagic, 8)) reader.fail("not a record file of nnsmc-pin (no NNSMCREC at its start)");
  const std::uint32_t version = reader.u32();
  if (version != kRecordVersion)
    reader.fail("a record file of format version " + std::to_string(version) + ", but this build reads version " +
                std::to_string(kRecordVersion) + " (export it again with this build)");
  return reader.text();
}

}  // namespace

template <class Record>
void save_record(const Record& record, const std::string& path) {
  Writer writer;
  writer.bytes.append(kRecordMagic, 8);
  writer.u32(kRecordVersion);
  writer.text(Fields<Record>::name);
  writer.value(record);
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write the record file " + partial + ": " + std::strerror(errno));
    out.write(writer.bytes.data(), static_cast<std::streamsize>(writer.bytes.size()));
    out.close();
    if (!out) {
      std::remove(partial.c_str());
      throw std::runtime_error("cannot write the record file " + partial + " (disk full?)");
    }
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(partial.c_str());
    throw std::runtime_error("cannot rename " + partial + " to " + path + ": " + why);
  }
}

template <class Record>
Record load_record(const std::string& path, std::vector<std::string>* notes) {
  Reader reader(read_file(path), path, notes);
  const std::string kind = read_header(reader);
  if (kind != Fields<Record>::name)
    reader.fail("holds a " + kind + ", not a " + Fields<Record>::name);
  Record record{};
  reader.root(record);
  if (!reader.at_end()) reader.fail("has bytes after its " + kind + " (a damaged file?)");
  adjust(record, reader);
  return record;
}

std::string record_kind(const std::string& path) {
  Reader reader(read_file(path), path, nullptr);
  return read_header(reader);
}

template NNSMC_API void save_record<RunSpec>(const RunSpec&, const std::string&);
template NNSMC_API RunSpec load_record<RunSpec>(const std::string&, std::vector<std::string>*);
template NNSMC_API void save_record<ControllerStepSpec>(const ControllerStepSpec&, const std::string&);
template NNSMC_API ControllerStepSpec load_record<ControllerStepSpec>(const std::string&, std::vector<std::string>*);

}  // namespace nnsmc
