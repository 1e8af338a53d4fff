#include <Eigen/SparseCholesky>
#include <cmath>
#include <vector>

#include "granheat/core/error.hpp"
#include "granheat/thermal/thermal_integrator.hpp"

namespace granheat {

void SteadyThermalSolver::advance(ThermalState& s, const ThermalNetwork& net, const std::vector<Vec3>& x,
                                  const std::vector<Vec3>& /*advection: not part of the network's steady state*/,
                                  Real /*dt*/) {
  const std::size_t n = s.grains;
  // Conductance Laplacian (plus ambient exchange) of the free grains; fixed
  // grains enter as known temperatures on the right-hand side.
  std::vector<Real> diag(s.ambient_conductance);
  std::vector<Eigen::Triplet<Real>> entries;
  entries.reserve(2 * net.size() + n);
  for (std::size_t c = 0; c < net.size(); ++c) {
    const Index i = net.first[c], j = net.second[c];
    const Real h = net.conductance[c];
    diag[i] += h;
    diag[j] += h;
    if (!s.fixed[i] && !s.fixed[j]) {
      entries.emplace_back(i, j, -h);
      entries.emplace_back(j, i, -h);
    }
  }
  // tau: far beyond the slowest relaxation time; the refinement below
  // removes the remaining 1/(1 + tau lambda) error geometrically.
  Real max_rate = 0.0;
  for (std::size_t i = 0; i < n; ++i) max_rate = std::max(max_rate, diag[i] / s.capacity[i]);
  if (max_rate == 0.0) return;  // no conduction at all
  const Real tau = 1e8 / max_rate;
  for (std::size_t i = 0; i < n; ++i)
    entries.emplace_back(i, i, s.fixed[i] ? 1.0 : diag[i] + s.capacity[i] / tau);
  Eigen::SparseMatrix<Real> a(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  a.setFromTriplets(entries.begin(), entries.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<Real>> solver(a);
  if (solver.info() != Eigen::Success) throw NumericalError("steady thermal solve: factorisation failed");

  Eigen::VectorXd b(n), theta(n);
  for (std::size_t f = 0; f < s.fields(); ++f) {
    Real* th = s.field(f);
    const Vec3& g = s.gradient[f];
    // Source part of the right-hand side: G . r_c terms, fixed neighbours,
    // sources and ambient.
    Eigen::VectorXd rhs0 = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
    for (std::size_t c = 0; c < net.size(); ++c) {
      const Index i = net.first[c], j = net.second[c];
      const Real flow = net.conductance[c] * g.dot(net.branch[c]);  // into i
      rhs0[i] += flow;
      rhs0[j] -= flow;
      if (s.fixed[j]) rhs0[i] += net.conductance[c] * th[j];
      if (s.fixed[i]) rhs0[j] += net.conductance[c] * th[i];
    }
    for (std::size_t i = 0; i < n; ++i) {
      rhs0[i] += s.source[i];
      // h (T_amb - G.x - theta): the -h theta part is on the diagonal.
      rhs0[i] += s.ambient_conductance[i] * (s.ambient_temperature - g.dot(x[i]));
    }
    for (std::size_t i = 0; i < n; ++i) theta[i] = th[i];
    for (int it = 0; it < 6; ++it) {
      for (std::size_t i = 0; i < n; ++i) b[i] = s.fixed[i] ? th[i] : rhs0[i] + s.capacity[i] / tau * theta[i];
      theta = solver.solve(b);
      ++stats_.steps;
    }
    for (std::size_t i = 0; i < n; ++i)
      if (!s.fixed[i]) th[i] = theta[i];
  }
  ++stats_.calls;
}

}  // namespace granheat
