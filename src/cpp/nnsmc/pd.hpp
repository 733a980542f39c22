// Joint-space PD, eq. (7), with and without gravity compensation. Twin of controllers/pd.py.
#pragma once

#include "model.hpp"

namespace nnsmc {

class PD;

struct PDSpec {
  using Law = PD;
  Vector kp, kd;
  bool gravity = false;  // pdg: add G^(q) of the nominal model
};
NNSMC_FIELDS(PDSpec, kp, kd, gravity)

}  // namespace nnsmc
