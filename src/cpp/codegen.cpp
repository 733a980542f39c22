// The generator of the kernel's generated dynamics (module nnsmc_pin._codegen, Python side in
// simulation/generated_dynamics.py): Pinocchio's own algorithms run once on casadi::SX for one
// model, given by its structure (codegen/joint_collection.hpp), and CasADi's code generator writes
// the recorded operations as plain C. The bodies'
// inertial parameters are inputs (10 per body, pinocchio::Inertia::toDynamicParameters order), so
// payloads and [nominal] mass scales reuse one compiled library; everything else in the model
// (joint types and placements, gravity, armature) is a constant of the code.
//
// The functions and their arguments are the kernel's calls of model/dynamics.hpp, one for one:
//   forward(q, v, tau, pi)             aba, local convention                        -> qddot
//   computed_torque(q, w, a, h, pi)    rnea(q, w, a) - rnea_0(q, h, 0)               -> tau
//   mass(q, pi)                        crba, both triangles                         -> M
//   coriolis(q, v, pi)                 computeCoriolisMatrix                         -> C
//   gravity(q, pi)                     computeGeneralizedGravity                     -> G
//   minverse(q, pi)                    computeMinverse, both triangles               -> M^-1
//   regressor(q, w, a, h)              Y(q, w, a) - Y_0(q, h, 0)                     -> Y
// where rnea_0 and Y_0 are those of the model without gravity (computed_torque.hpp's polarization).
#include "codegen/symbolic.hpp"  // first: Pinocchio's casadi header precedes its others

#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <stdexcept>
#include <string>

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using namespace nnsmc::codegen;

// Write the seven functions of the model of `structure` as C into folder/name.
void generate(const ModelStructure& structure, const std::string& folder, const std::string& name) {
  const Symbols symbols(arm_model(structure));
  std::vector<casadi::Function> functions;
  add_motion_functions(symbols, functions);
  add_term_functions(symbols, functions);
  // The kernel calls the functions through fixed C types and reads dense outputs (generated.hpp).
  casadi::CodeGenerator generator(name, casadi::Dict{{"casadi_int", "long long int"},
                                                     {"casadi_real", "double"},
                                                     {"with_header", false},
                                                     {"with_mem", false}});
  for (const auto& function : functions) {
    if (!function.sparsity_out(0).is_dense())
      throw std::runtime_error("the generated " + function.name() + " has a sparse output");
    generator.add(function);
  }
  generator.generate(folder + "/");
}

}  // namespace

NB_MODULE(_codegen, m) {
  m.doc() = "The generator of the kernel's dynamics code (see nnsmc_pin.simulation.generated_dynamics).";
  m.def("casadi_version", []() { return std::string(casadi::CasadiMeta::version()); });
  m.def("c_compiler", []() { return std::string(NNSMC_C_COMPILER); },
        "The C compiler that built the package, which compiles the generated code.");
  m.def("joint_kinds", &joint_kinds, "The joint types the generator covers, by Pinocchio's short names.");
  m.def(
      "generate",
      [](std::vector<long> parents, std::vector<std::string> kinds, std::vector<double> axes,
         std::vector<double> rotations, std::vector<double> translations, std::vector<double> armature,
         std::vector<double> gravity, const std::string& folder, const std::string& name) {
        const ModelStructure structure{std::move(parents),      std::move(kinds),    std::move(axes),
                                       std::move(rotations),    std::move(translations),
                                       std::move(armature),     std::move(gravity)};
        nb::gil_scoped_release release;
        generate(structure, folder, name);
      },
      "parents"_a, "kinds"_a, "axes"_a, "rotations"_a, "translations"_a, "armature"_a, "gravity"_a, "folder"_a,
      "name"_a,
      "Write the generated dynamics of the model of this structure (joint_collection.hpp's ModelStructure) as C "
      "source into folder/name; ValueError for a joint type outside joint_kinds().");
}
