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
                                                   const MeanFlowMotion& motion, Real dt, int threads) {
  // One branch-free pass over the grains computes the new theta into scratch
  // and the Gershgorin bound min C_i / (sum_c H_c + h_i) (as
  // explicit_stable_step); the new values replace theta only when the step
  // is stable. The rates are those of conduction_rates + add_advection
  // (h_i = 0 adds nothing), with v'_i = v_i - gamma_dot (y_i - Ly/2) e_x.
  const std::size_t n = s.grains, fields = s.fields();
  rate_.resize(s.theta.size());
  const Real* flow_sum = inflow.data();
  const Real* h_sum = conductance_sum.data();
  const Real* capacity = s.capacity.data();
  const Real* source = s.source.data();
  const Real* ambient = s.ambient_conductance.data();
  const char* fixed = s.fixed.data();
  const Vec3* v = motion.velocity;
  const Real t_ambient = s.ambient_temperature, shear_rate = motion.shear_rate, mid = motion.mid_height;
  constexpr Real kNone = std::numeric_limits<Real>::infinity();
  auto update = [&](std::size_t lo, std::size_t hi) {
    Real stable = kNone;
#pragma omp simd reduction(min : stable)
    for (std::size_t i = lo; i < hi; ++i) {
      const Real sum_h = ambient[i] + h_sum[i];
      const Real bound = fixed[i] == 0 && sum_h > 0.0 ? capacity[i] / sum_h : kNone;
      stable = std::min(stable, bound);
    }
    for (std::size_t f = 0; f < fields; ++f) {
      const Vec3 g = s.gradient[f];
      const Real* th = s.field(f);
      const Real* flow = flow_sum + f * n;
      Real* next = rate_.data() + f * n;
#pragma omp simd
      for (std::size_t i = lo; i < hi; ++i) {
        const Vec3& xi = x[i];
        Real rate = flow[i] + source[i];
        rate += ambient[i] * (t_ambient - g.dot(xi) - th[i]);
        rate /= capacity[i];
        const Real vx = v[i].x() - shear_rate * (xi.y() - mid);
        rate -= g.x() * vx + g.y() * v[i].y() + g.z() * v[i].z();
        next[i] = fixed[i] != 0 ? th[i] : th[i] + dt * rate;
      }
    }
    return stable;
  };
  Real stable = kNone;
  if (threads > 1) {
    const auto chunks = static_cast<std::size_t>(threads);
#pragma omp parallel for schedule(static) num_threads(threads) reduction(min : stable)
    for (std::size_t k = 0; k < chunks; ++k)
      stable = std::min(stable, update(chunk_begin(n, chunks, k), chunk_begin(n, chunks, k + 1)));
  } else {
    stable = update(0, n);
  }
  if (substeps(stable, dt) != 1) return false;
  s.theta.swap(rate_);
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
