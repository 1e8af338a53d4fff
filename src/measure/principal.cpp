#include "granheat/measure/principal.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

namespace granheat {

ShearPlanePrincipal shear_plane_principal(const Mat3& t) {
  Eigen::Matrix2d block;
  const Real off = 0.5 * (t(0, 1) + t(1, 0));
  block << t(0, 0), off, off, t(1, 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(block);  // ascending eigenvalues
  ShearPlanePrincipal p;
  p.major = solver.eigenvalues()(1);
  p.minor = solver.eigenvalues()(0);
  const Eigen::Vector2d e = solver.eigenvectors().col(1);
  Real beta = std::atan2(-e.y(), e.x()) * 180.0 / std::numbers::pi;  // clockwise from x
  if (beta <= -90.0) beta += 180.0;
  if (beta > 90.0) beta -= 180.0;
  p.beta_degrees = beta;
  p.zz = t(2, 2);
  return p;
}

}  // namespace granheat
