#pragma once
// Eigen-analysis in the shear plane (PHYSICS.md 3): eigenvalues 1 (major,
// the larger: compressive for stresses positive in compression) and 2 (minor)
// of the x-y block, and the angle beta of the major direction.
//
// beta is measured from the flow direction x towards -y (clockwise seen from
// +z), in degrees in (-90, 90]. With our shear sense (top image moving +x,
// v_x = gamma_dot y) the compression axis of simple shear lies along (1, -1),
// i.e. beta = +45 deg, as in the paper's Fig. 1c.
#include "granheat/core/types.hpp"

namespace granheat {

struct ShearPlanePrincipal {
  Real major = 0.0;  // eigenvalue 1
  Real minor = 0.0;  // eigenvalue 2
  Real beta_degrees = 0.0;
  Real zz = 0.0;
};

ShearPlanePrincipal shear_plane_principal(const Mat3& t);

}  // namespace granheat
