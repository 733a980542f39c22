// The sliding surface s = e' + lambda e, eq. (7)-(8). Twin of controllers/sliding_surface.py.
#pragma once

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

// e' = v - q_d' and s = e' + lambda e [rad/s], eq. (7)-(8).
inline void slope_surface(const Vector& slope, const Vector& q, const Vector& v,
                          const ReferenceSample& ref, Vector& s, Vector& edot) {
  edot.noalias() = v - ref.v;
  s = edot + slope.cwiseProduct(q - ref.q);
}

}  // namespace nnsmc
