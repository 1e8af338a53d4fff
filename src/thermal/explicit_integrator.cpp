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
  const Real stable = explicit_stable_step(s, net);
  const long n = substeps(stable, dt);
  const Real h = dt / static_cast<Real>(n);
  for (long k = 0; k < n; ++k) {
    conduction_rates(s, net, x, rate_);
    add_advection(s, advection, rate_);
    for (std::size_t i = 0; i < rate_.size(); ++i) s.theta[i] += h * rate_[i];
  }
  record(n, stable);
}

bool ExplicitThermalIntegrator::advance_with_flows(ThermalState& s, const std::vector<Real>& inflow,
                                                   const std::vector<Real>& conductance_sum, const std::vector<Vec3>& x,
                                                   const std::vector<Vec3>& advection, Real dt, int threads) {
  const std::size_t n = s.grains;
  // Gershgorin bound min C_i / (sum_c H_c + h_i), as explicit_stable_step.
  auto bound = [&](std::size_t i) {
    const Real sum_h = s.ambient_conductance[i] + conductance_sum[i];
    return !s.fixed[i] && sum_h > 0.0 ? s.capacity[i] / sum_h : std::numeric_limits<Real>::infinity();
  };
  Real stable = std::numeric_limits<Real>::infinity();
  if (threads > 1) {
#pragma omp parallel for schedule(static) reduction(min : stable) num_threads(threads)
    for (std::size_t i = 0; i < n; ++i) stable = std::min(stable, bound(i));
  } else {
    for (std::size_t i = 0; i < n; ++i) stable = std::min(stable, bound(i));
  }
  if (substeps(stable, dt) != 1) return false;
  // The rates of conduction_rates + add_advection, then one Euler step.
  parallel_for(n, threads, [&](std::size_t i) {
    if (s.fixed[i]) return;
    for (std::size_t f = 0; f < s.fields(); ++f) {
      const Vec3& g = s.gradient[f];
      Real* th = s.field(f);
      Real rate = inflow[f * n + i] + s.source[i];
      if (s.ambient_conductance[i] > 0.0)
        rate += s.ambient_conductance[i] * (s.ambient_temperature - g.dot(x[i]) - th[i]);
      rate /= s.capacity[i];
      if (!advection.empty()) rate -= g.dot(advection[i]);
      th[i] += dt * rate;
    }
  });
  record(1, stable);
  return true;
}

std::unique_ptr<ThermalIntegrator> make_thermal_integrator(const ThermalConfig& c) {
  if (c.integrator == "explicit") return std::make_unique<ExplicitThermalIntegrator>(c.substeps);
  if (c.integrator == "cvode")
    return std::make_unique<CvodeThermalIntegrator>(c.relative_tolerance, c.absolute_tolerance);
  if (c.integrator == "steady") return std::make_unique<SteadyThermalSolver>();
  throw ConfigError("thermal.integrator", "unknown integrator '" + c.integrator + "'");
}

}  // namespace granheat
