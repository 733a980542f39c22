// The run specification's structs of joint-space PD, eq. (7), with and without gravity compensation, with
// their field lists: declarations only, read by the binding layer and the loop. The implementation is
// nnsmc/controllers/pd.hpp.
#pragma once

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

class PD;

struct PDSpec {
  using Law = PD;
  Vector kp, kd;
  bool gravity = false;  // pdg: add G^(q) of the nominal model
};
NNSMC_FIELDS(PDSpec, kp, kd, gravity)

}  // namespace nnsmc
