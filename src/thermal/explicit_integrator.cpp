#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "granheat/core/error.hpp"
#include "granheat/core/parallel.hpp"
#include "granheat/thermal/thermal_integrator.hpp"

namespace granheat {

void add_advection(const ThermalState& s, const std::vector<Vec3>& advection, std::vector<Real>& rate) {
  if (advection.empty()) return;
  for (std::size_t f = 0; f < s.fields(); ++f) {
    const Vec3& g = s.gradient[f];
    if (g.isZero()) continue;
    Real* r = rate.data() + f * s.grains;
    for (std::size_t i = 0; i < s.grains; ++i)
      if (!s.fixed[i]) r[i] -= g.dot(advection[i]);
  }
}

long ExplicitThermalIntegrator::substeps(Real stable, Real dt) const {
  if (fixed_substeps_ == 0)  // automatic sub-cycling at 90% of the Gershgorin bound
    return std::isfinite(stable) ? std::max(1L, static_cast<long>(std::ceil(dt / (0.9 * stable)))) : 1;
  if (dt / static_cast<Real>(fixed_substeps_) > stable) {
    throw NumericalError("explicit thermal step " + std::to_string(dt / static_cast<Real>(fixed_substeps_)) +
                         " exceeds the stability bound min C/sum H = " + std::to_string(stable) +
                         " of the current network: set thermal.substeps = 0 (automatic) or >= " +
                         std::to_string(static_cast<long>(std::ceil(dt / stable))));
  }
  return fixed_substeps_;
}

void ExplicitThermalIntegrator::record(long n, Real stable) {
  ++stats_.calls;
  stats_.steps += n;
  stats_.rhs_evaluations += n;
  stats_.max_substeps = std::max(stats_.max_substeps, n);
  if (std::isfinite(stable) && (stats_.min_stable_step == 0 || stable < stats_.min_stable_step))
    stats_.min_stable_step = stable;
}

void ExplicitThermalIntegrator::advance(ThermalState& s, const ThermalNetwork& net, const std::vector<Vec3>& x,
                                        const std::vector<Vec3>& advection, Real dt) {
  const Real stable = explicit_stable_step(s, net, sum_h_);
  const long n = substeps(stable, dt);
  const Real h = dt / static_cast<Real>(n);
  for (long k = 0; k < n; ++k) {
    conduction_rates(s, net, x, rate_);
    add_advection(s, advection, rate_);
    for (std::size_t i = 0; i < rate_.size(); ++i) s.theta[i] += h * rate_[i];
  }
  record(n, stable);
}

// Grains [lo, hi): the new theta into s.next, and the smallest Gershgorin
// bound. (Limited by memory traffic, not arithmetic: AVX-512 clones of it
// measured no faster.)
Real FusedThermalStep::range(std::size_t lo, std::size_t hi) const {
  constexpr Real kNone = std::numeric_limits<Real>::infinity();
  const std::size_t row = stride;  // a local copy, kept in a register
  Real stable = kNone;
#pragma omp simd reduction(min : stable)
  for (std::size_t i = lo; i < hi; ++i) {
    const Real sum_h = ambient[i] + sums[i * row + fields];
    const Real bound = fixed[i] == 0 && sum_h > 0.0 ? capacity[i] / sum_h : kNone;
    stable = stable < bound ? stable : bound;
  }
  for (std::size_t f = 0; f < fields; ++f) {
    const Real gx = gradient[3 * f], gy = gradient[3 * f + 1], gz = gradient[3 * f + 2];
    const Real* th = theta + f * grains;
    Real* out = next + f * grains;
#pragma omp simd
    for (std::size_t i = lo; i < hi; ++i) {
      const Real* xi = x + 3 * i;
      const Real* vi = v + 3 * i;
      Real rate = sums[i * row + f] + source[i];
      rate += ambient[i] * (t_ambient - (gx * xi[0] + gy * xi[1] + gz * xi[2]) - th[i]);
      rate /= capacity[i];
      const Real vx = vi[0] - shear_rate * (xi[1] - mid_height);  // v'_x
      rate -= gx * vx + gy * vi[1] + gz * vi[2];
      out[i] = fixed[i] != 0 ? th[i] : th[i] + dt * rate;
    }
  }
  return stable;
}

FusedThermalStep ExplicitThermalIntegrator::begin_fused_step(const ThermalState& s, const std::vector<Real>& heat_sums,
                                                             const std::vector<Vec3>& x, const MeanFlowMotion& motion,
                                                             Real dt) {
  // The rates are those of conduction_rates + add_advection (h_i = 0 adds
  // nothing), with v'_i = v_i - gamma_dot (y_i - Ly/2) e_x.
  rate_.resize(s.theta.size());
  static_assert(sizeof(Vec3) == 3 * sizeof(Real));
  return FusedThermalStep{heat_sums.data(),
                          heat_sums_stride(s.fields()),
                          s.fields(),
                          s.grains,
                          s.capacity.data(),
                          s.source.data(),
                          s.ambient_conductance.data(),
                          s.fixed.data(),
                          x.data()->data(),
                          motion.velocity->data(),
                          s.gradient.data()->data(),
                          s.theta.data(),
                          rate_.data(),
                          s.ambient_temperature,
                          motion.shear_rate,
                          motion.mid_height,
                          dt};
}

bool ExplicitThermalIntegrator::finish_fused_step(ThermalState& s, Real stable, Real dt) {
  if (substeps(stable, dt) != 1) return false;
  s.theta.swap(rate_);
  record(1, stable);
  ++stats_.fused_steps;
  return true;
}

std::unique_ptr<ThermalIntegrator> make_thermal_integrator(const ThermalConfig& c) {
  if (c.integrator == "explicit") return std::make_unique<ExplicitThermalIntegrator>(c.substeps);
  if (c.integrator == "cvode")
    return std::make_unique<CvodeThermalIntegrator>(
        c.relative_tolerance, c.absolute_tolerance,
        c.linear_solver == "klu" ? CvodeLinearSolver::Klu : CvodeLinearSolver::Gmres);
  if (c.integrator == "steady") return std::make_unique<SteadyThermalSolver>();
  throw ConfigError("thermal.integrator", "unknown integrator '" + c.integrator + "'");
}

}  // namespace granheat
