// The robot model: its text (Pinocchio's Boost serialization, compiled here once) and its generated
// library (model/generated.hpp). Its rigid-body terms are in dynamics.cpp: the two units cost
// about a gigabyte each to compile, and together 1.7 GB.
#include <dlfcn.h>

#include <pinocchio/serialization.hpp>  // Model::loadFromString (Boost text archive)
#include <stdexcept>

#include "nnsmc/model/robot_model.hpp"
#include "nnsmc/model/generated.hpp"

namespace nnsmc {

namespace {

// The symbols of a generated library: CasADi's names, codegen.cpp's functions.
constexpr const char* kFunctionNames[GeneratedLibrary::COUNT] = {
    "forward", "computed_torque", "mass", "coriolis", "gravity", "minverse", "regressor"};

using Work = int (*)(long long int* arguments, long long int* results, long long int* integers, long long int* reals);
using Key = const char* (*)();

}  // namespace

RobotModel::RobotModel(const std::string& serialized) : text(serialized) {
  model.loadFromString(serialized);
  model_no_gravity = model;
  model_no_gravity.gravity.setZero();
  parameters.resize(10 * (model.njoints - 1));
  for (int j = 1; j < model.njoints; ++j) parameters.segment<10>(10 * (j - 1)) = model.inertias[j].toDynamicParameters();
}

GeneratedLibrary::GeneratedLibrary(const std::string& path, const std::string& key) : path_(path), key_(key) {
  handle_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle_ == nullptr) throw std::runtime_error(std::string("cannot load ") + path + ": " + dlerror());
  const auto symbol = [&](const std::string& name) {
    void* address = dlsym(handle_, name.c_str());
    if (address == nullptr) {
      dlclose(handle_);
      throw std::runtime_error(path + " has no function " + name);
    }
    return address;
  };
  const std::string found = reinterpret_cast<Key>(symbol("nnsmc_generated_key"))();
  if (found != key) {
    dlclose(handle_);
    throw std::runtime_error(path + " was generated for the structure " + found + ", not " + key);
  }
  for (int f = 0; f < COUNT; ++f) {
    Entry& entry = entries_[f];
    entry.eval = reinterpret_cast<Eval>(symbol(kFunctionNames[f]));
    reinterpret_cast<Work>(symbol(std::string(kFunctionNames[f]) + "_work"))(&entry.arguments, &entry.results,
                                                                          &entry.integers, &entry.reals);
  }
}

GeneratedLibrary::~GeneratedLibrary() { dlclose(handle_); }

GeneratedCall::GeneratedCall(std::shared_ptr<const GeneratedLibrary> library) : library_(std::move(library)) {
  long long int arguments = 0, results = 0, integers = 0, reals = 0;
  for (int f = 0; f < GeneratedLibrary::COUNT; ++f) {
    const auto& entry = (*library_)[static_cast<GeneratedLibrary::Function>(f)];
    arguments = std::max(arguments, entry.arguments);
    results = std::max(results, entry.results);
    integers = std::max(integers, entry.integers);
    reals = std::max(reals, entry.reals);
  }
  arguments_.resize(arguments);
  results_.resize(results);
  integers_.resize(integers);
  reals_.resize(reals);
}

void GeneratedCall::operator()(GeneratedLibrary::Function f, std::initializer_list<const double*> in, double* out) {
  std::copy(in.begin(), in.end(), arguments_.begin());
  results_[0] = out;
  (*library_)[f].eval(arguments_.data(), results_.data(), integers_.data(), reals_.data(), 0);
}

}  // namespace nnsmc
