#include <cmath>
#include <string>

#include "granheat/core/error.hpp"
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

void ExplicitThermalIntegrator::advance(ThermalState& s, const ThermalNetwork& net, const std::vector<Vec3>& x,
                                        const std::vector<Vec3>& advection, Real dt) {
  const Real stable = explicit_stable_step(s, net);
  long n = fixed_substeps_;
  if (n == 0) {
    // Automatic sub-cycling at 90% of the Gershgorin bound.
    n = std::isfinite(stable) ? std::max(1L, static_cast<long>(std::ceil(dt / (0.9 * stable)))) : 1;
  } else if (dt / static_cast<Real>(n) > stable) {
    throw NumericalError("explicit thermal step " + std::to_string(dt / static_cast<Real>(n)) +
                         " exceeds the stability bound min C/sum H = " + std::to_string(stable) +
                         " of the current network: set thermal.substeps = 0 (automatic) or >= " +
                         std::to_string(static_cast<long>(std::ceil(dt / stable))));
  }
  const Real h = dt / static_cast<Real>(n);
  for (long k = 0; k < n; ++k) {
    conduction_rates(s, net, x, rate_);
    add_advection(s, advection, rate_);
    for (std::size_t i = 0; i < rate_.size(); ++i) s.theta[i] += h * rate_[i];
  }
  ++stats_.calls;
  stats_.steps += n;
  stats_.rhs_evaluations += n;
  stats_.max_substeps = std::max(stats_.max_substeps, n);
  if (std::isfinite(stable) && (stats_.min_stable_step == 0 || stable < stats_.min_stable_step))
    stats_.min_stable_step = stable;
}

std::unique_ptr<ThermalIntegrator> make_thermal_integrator(const ThermalConfig& c) {
  if (c.integrator == "explicit") return std::make_unique<ExplicitThermalIntegrator>(c.substeps);
  if (c.integrator == "cvode")
    return std::make_unique<CvodeThermalIntegrator>(c.relative_tolerance, c.absolute_tolerance);
  if (c.integrator == "steady") return std::make_unique<SteadyThermalSolver>();
  throw ConfigError("thermal.integrator", "unknown integrator '" + c.integrator + "'");
}

}  // namespace granheat
