#include "granheat/measure/heat_flux.hpp"

#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "granheat/contact/conduction.hpp"
#include "granheat/core/parallel.hpp"
#include "granheat/measure/floating_clusters.hpp"

namespace granheat {

ThermalMeasurement measure_heat_flux(const ThermalState& s, const ThermalNetwork& net, const Particles& p,
                                     const LeesEdwardsCell& cell, int threads) {
  ThermalMeasurement m;
  m.fields = s.fields();
  const Real volume = cell.volume();
  const std::size_t n = s.grains;
  // q_adv must not depend on the arbitrary constant of theta in a cluster
  // that exchanges no heat with the conducting network: there theta_i is
  // taken relative to the cluster's capacity-weighted mean
  // (floating_clusters.hpp).
  const FloatingClusters floating = m.fields > 0 ? floating_clusters(net, s, cell) : FloatingClusters{};
  for (std::size_t f = 0; f < m.fields; ++f) {
    const Real* th = s.field(f);
    const std::vector<Real> theta_adv = theta_relative_to_floating_means(s, f, floating);
    const Vec3& g = s.gradient[f];
    Vec3 q_cond = parallel_sum(net.size(), threads, Vec3(Vec3::Zero()), [&](std::size_t c) -> Vec3 {
      const Index i = net.first[c], j = net.second[c];
      // i -> j: minus the heat into i (-(h x) is (-h) x bit for bit).
      const Real phi = -contact::heat_flow(net.conductance[c], g, net.branch[c], th[j], th[i]);
      return phi * net.branch[c];
    });
    // (C_i theta_i v'_i, T_i) summed over the grains; theta_i relative to
    // its floating cluster's mean in the first.
    const Eigen::Vector4d grain_sums =
        parallel_sum(n, threads, Eigen::Vector4d(Eigen::Vector4d::Zero()), [&](std::size_t i) -> Eigen::Vector4d {
          Eigen::Vector4d sum;
          sum << s.capacity[i] * theta_adv[i] * cell.peculiar_velocity(p.velocity[i], p.position[i]),
              s.temperature(f, i, p.position[i]);
          return sum;
        });
    Vec3 q_adv = grain_sums.head<3>();
    const Real mean_t = grain_sums[3];
    q_cond /= volume;
    q_adv /= volume;
    m.q_cond.push_back(q_cond);
    m.q_adv.push_back(q_adv);
    const Real g2 = g.squaredNorm();
    const Real nan = std::numeric_limits<Real>::quiet_NaN();
    m.k_along_gradient.push_back(g2 > 0 ? -(q_cond + q_adv).dot(g) / g2 : nan);
    m.k_cond_along_gradient.push_back(g2 > 0 ? -q_cond.dot(g) / g2 : nan);
    m.mean_temperature.push_back(n > 0 ? mean_t / static_cast<Real>(n) : nan);
  }
  if (m.fields == 3) {
    Mat3 gradients, total, conductive;
    for (int f = 0; f < 3; ++f) {
      gradients.col(f) = s.gradient[f];
      conductive.col(f) = m.q_cond[f];
      total.col(f) = m.q_cond[f] + m.q_adv[f];
    }
    const Eigen::FullPivLU<Mat3> lu(gradients);
    if (lu.isInvertible()) {
      m.tensor = true;
      const Mat3 inverse = lu.inverse();
      m.k_direct = -total * inverse;
      m.k_direct_cond = -conductive * inverse;
      m.principal_k_direct = shear_plane_principal(0.5 * (m.k_direct + m.k_direct.transpose()));
    }
  }
  return m;
}

}  // namespace granheat
