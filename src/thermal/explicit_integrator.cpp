#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "granheat/core/error.hpp"
#include "granheat/core/format.hpp"
#include "granheat/core/parallel.hpp"
#include "granheat/core/stop_flag.hpp"
#include "granheat/thermal/thermal_integrator.hpp"

namespace granheat {

namespace {

std::string format_real(Real x) { return format("%.6g", x); }

}  // namespace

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
  if (fixed_substeps_ == 0) {  // automatic sub-cycling at 90% of the Gershgorin bound
    if (!std::isfinite(stable)) return 1;
    // Counted in double: a tiny bound must not overflow the conversion.
    const Real n = std::ceil(dt / (0.9 * stable));
    if (!(n <= kMaxThermalSubsteps)) {
      throw NumericalError("the explicit thermal step of " + format_real(dt) + " needs " + format_real(n) +
                           " sub-steps at the stability bound min C/sum H = " + format_real(stable) +
                           " of the current network, more than " + format_real(kMaxThermalSubsteps) +
                           ": the heat capacities are too small for the conductances (raise thermal.time_scale "
                           "or material.heat_capacity, lower material.conductivity or thermal.ambient_coefficient), "
                           "or use thermal.integrator = \"cvode\" or \"steady\"");
    }
    return std::max(1L, static_cast<long>(n));
  }
  if (!(dt / static_cast<Real>(fixed_substeps_) <= stable)) {
    const Real needed = std::ceil(dt / stable);
    throw NumericalError("explicit thermal step " + format_real(dt / static_cast<Real>(fixed_substeps_)) +
                         " exceeds the stability bound min C/sum H = " + format_real(stable) +
                         " of the current network: set thermal.substeps = 0 (automatic) or >= " + format_real(needed));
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
    throw_if_stop_signalled("during the explicit thermal sub-steps");
    conduction_rates(s, net, x, rate_);
    add_advection(s, advection, rate_);
    for (std::size_t i = 0; i < rate_.size(); ++i) s.theta[i] += h * rate_[i];
  }
  record(n, stable);
}

namespace {

// The fused step's update of grains [begin, end) for Fields fields: each
// grain's row of sums, capacity and velocity read once for every field and
// its bound, with one division (1 / C); ratio[i] = sum_h / C of the free
// grains (0 for the fixed ones). Local: the grains may have sources, ambient
// exchange or a fixed temperature (every term of the rate); without them
// (Local false) the terms are left out, and so are the positions when the
// mean flow is at rest (Sheared false: v'_x = v_x). Leaving out a zero term
// changes no bit of the result, short of the sign of a zero.
template <std::size_t Fields, bool Local, bool Sheared>
[[gnu::always_inline]] inline void fused_update(const FusedThermalStep& s, std::size_t begin, std::size_t end,
                                                Real* ratio) {
  constexpr std::size_t kStride = heat_sums_stride(Fields);
  std::array<const Real*, Fields> theta{};
  std::array<Real*, Fields> next{};
  std::array<Real, Fields> gx{}, gy{}, gz{};
  for (std::size_t f = 0; f < Fields; ++f) {
    theta[f] = s.theta + f * s.grains;
    next[f] = s.next + f * s.grains;
    gx[f] = s.gradient[3 * f];
    gy[f] = s.gradient[3 * f + 1];
    gz[f] = s.gradient[3 * f + 2];
  }
  const Real *sums = s.sums, *capacity = s.capacity, *source = s.source, *ambient = s.ambient, *x = s.x, *v = s.v;
  const char* fixed = s.fixed;
  const Real t_ambient = s.t_ambient, shear_rate = s.shear_rate, mid_height = s.mid_height, dt = s.dt;
#pragma omp simd
  for (std::size_t i = begin; i < end; ++i) {
    const Real* row = sums + i * kStride;
    const Real* vi = v + 3 * i;
    const Real inverse_c = 1.0 / capacity[i];
    Real vx = vi[0];  // v'_x
    if constexpr (Local || Sheared) vx -= shear_rate * (x[3 * i + 1] - mid_height);
    if constexpr (Local) {
      const Real* xi = x + 3 * i;
      const bool free = fixed[i] == 0;
      const Real h_over_ci = (ambient[i] + row[Fields]) * inverse_c;
      ratio[i] = free ? h_over_ci : 0.0;
      for (std::size_t f = 0; f < Fields; ++f) {
        const Real th = theta[f][i];
        Real rate = row[f] + source[i];
        rate += ambient[i] * (t_ambient - (gx[f] * xi[0] + gy[f] * xi[1] + gz[f] * xi[2]) - th);
        rate *= inverse_c;
        rate -= gx[f] * vx + gy[f] * vi[1] + gz[f] * vi[2];
        // cppcheck-suppress unreadVariable ; a store through the field's pointer (a false positive)
        next[f][i] = free ? th + dt * rate : th;
      }
    } else {
      ratio[i] = row[Fields] * inverse_c;
      for (std::size_t f = 0; f < Fields; ++f) {
        const Real th = theta[f][i];
        Real rate = row[f] * inverse_c;
        rate -= gx[f] * vx + gy[f] * vi[1] + gz[f] * vi[2];
        // cppcheck-suppress unreadVariable ; a store through the field's pointer (a false positive)
        next[f][i] = th + dt * rate;
      }
    }
  }
}

// FusedThermalStep::range for Fields fields, chunk by chunk (fused_update,
// its lighter forms without local terms); the bound's reduction
// is a loop of its own over the chunk (in the same loop it keeps GCC from
// vectorizing the update).
template <std::size_t Fields>
[[gnu::always_inline]] inline Real fused_range(const FusedThermalStep& s, std::size_t lo, std::size_t hi) {
  constexpr std::size_t kChunk = 256;
  const bool sheared = s.shear_rate != 0.0;
  // The largest sum_h / C of the free grains: the smallest Gershgorin bound
  // is its inverse.
  Real most = 0.0;
  std::array<Real, kChunk> h_over_c;  // NOLINT(cppcoreguidelines-pro-type-member-init): written before read
  for (std::size_t begin = lo; begin < hi; begin += kChunk) {
    const std::size_t end = std::min(hi, begin + kChunk);
    Real* ratio = h_over_c.data() - begin;
    if (s.local_terms)
      fused_update<Fields, true, true>(s, begin, end, ratio);
    else if (sheared)
      fused_update<Fields, false, true>(s, begin, end, ratio);
    else
      fused_update<Fields, false, false>(s, begin, end, ratio);
#pragma omp simd reduction(max : most)
    for (std::size_t k = 0; k < end - begin; ++k) most = most > h_over_c[k] ? most : h_over_c[k];
  }
  return most > 0.0 ? 1.0 / most : std::numeric_limits<Real>::infinity();
}

// FusedThermalStep::range, also compiled for AVX2 on x86-64 and picked at
// load time (twice the grains per instruction); the fused_range bodies are
// inlined into each clone (always_inline). No FMA contraction in this file
// (CMakeLists.txt): both give the same bits. A function of this file only:
// clang wants every declaration of a multiversioned function to carry the
// attribute.
#if GRANHEAT_SIMD_X86
[[gnu::target_clones("avx2", "default")]]
#endif
Real fused_range_for_fields(const FusedThermalStep& s, std::size_t lo, std::size_t hi) {
  switch (s.fields) {  // 1 to 3 (begin_fused_step)
    case 1: return fused_range<1>(s, lo, hi);
    case 2: return fused_range<2>(s, lo, hi);
    default: return fused_range<3>(s, lo, hi);
  }
}

}  // namespace

// Grains [lo, hi): the new theta into s.next, and the smallest Gershgorin
// bound.
Real FusedThermalStep::range(std::size_t lo, std::size_t hi) const { return fused_range_for_fields(*this, lo, hi); }

FusedThermalStep ExplicitThermalIntegrator::begin_fused_step(const ThermalState& s, const std::vector<Real>& heat_sums,
                                                             const std::vector<Vec3>& x, const MeanFlowMotion& motion,
                                                             Real dt, bool local_terms) {
  // The rates are those of conduction_rates + add_advection (h_i = 0 adds
  // nothing), with v'_i = v_i - gamma_dot (y_i - Ly/2) e_x.
  if (s.fields() == 0 || s.fields() > 3)  // at most as many as the contact pass fuses (detail::kMaxFusedFields)
    throw Error("fused thermal step of " + std::to_string(s.fields()) + " temperature fields (1 to 3)");
  rate_.resize(s.theta.size());
  static_assert(sizeof(Vec3) == 3 * sizeof(Real));
  return FusedThermalStep{heat_sums.data(),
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
                          dt,
                          local_terms};
}

bool ExplicitThermalIntegrator::finish_fused_step(ThermalState& s, Real stable, Real dt) {
  if (substeps(stable, dt) != 1) return false;
  s.theta.swap(rate_);
  record(1, stable);
  ++stats_.fused_steps;
  return true;
}

}  // namespace granheat
