// A compiled library of generated dynamics (src/cpp/codegen.cpp writes its C, Python's
// simulation/generated_dynamics.py compiles and caches it) and the workspace that calls it.
// Every function has CasADi's C signature; a library is checked against the key that Python
// computed from the model's structure before any of its functions is used.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "nnsmc/api.hpp"

namespace nnsmc {

class NNSMC_API GeneratedLibrary {
 public:
  // The functions of codegen.cpp, in its order.
  enum Function { FORWARD, COMPUTED_TORQUE, MASS, CORIOLIS, GRAVITY, MINVERSE, REGRESSOR, COUNT };

  using Eval = int (*)(const double** arg, double** res, long long int* iw, double* w, int mem);

  struct Entry {
    Eval eval = nullptr;
    long long int arguments = 0, results = 0, integers = 0, reals = 0;  // workspace sizes
  };

  // dlopen `path`; std::runtime_error if it does not load, lacks a function, or was generated for
  // another structure than `key` names.
  GeneratedLibrary(const std::string& path, const std::string& key);
  ~GeneratedLibrary();
  GeneratedLibrary(const GeneratedLibrary&) = delete;
  GeneratedLibrary& operator=(const GeneratedLibrary&) = delete;

  const Entry& operator[](Function f) const { return entries_[f]; }

  // Where it was loaded from, and the structure key it carries (a record file names them:
  // realtime/record_file.hpp).
  const std::string& path() const { return path_; }
  const std::string& key() const { return key_; }

 private:
  std::string path_, key_;
  void* handle_ = nullptr;
  std::array<Entry, COUNT> entries_;
};

// One run's scratch space for the library's functions (the functions themselves keep no state,
// so runs on many threads share one library).
class NNSMC_API GeneratedCall {
 public:
  explicit GeneratedCall(std::shared_ptr<const GeneratedLibrary> library);

  void operator()(GeneratedLibrary::Function f, std::initializer_list<const double*> in, double* out);

 private:
  std::shared_ptr<const GeneratedLibrary> library_;
  std::vector<const double*> arguments_;
  std::vector<double*> results_;
  std::vector<long long int> integers_;
  std::vector<double> reals_;
};

}  // namespace nnsmc
