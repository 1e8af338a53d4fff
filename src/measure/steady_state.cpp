#include "granheat/measure/steady_state.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace granheat {

SteadyStatistics steady_statistics(std::span<const Real> x) {
  SteadyStatistics s;
  s.samples = x.size();
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  if (x.empty()) {
    s.mean = s.std = s.stderr_mean = nan;
    return s;
  }
  const auto n = static_cast<Real>(x.size());
  for (const Real v : x) s.mean += v;
  s.mean /= n;
  Real var = 0;
  for (const Real v : x) var += (v - s.mean) * (v - s.mean);
  var /= n;
  s.std = std::sqrt(var);
  if (x.size() < 2) {
    s.stderr_mean = nan;
    return s;
  }
  if (var == 0) {
    s.stderr_mean = 0;
    return s;
  }
  Real tau = 0.5;
  for (std::size_t t = 1; t < x.size(); ++t) {
    Real c = 0;
    for (std::size_t i = 0; i + t < x.size(); ++i) c += (x[i] - s.mean) * (x[i + t] - s.mean);
    tau += c / (n * var);
    if (static_cast<Real>(t) >= 5.0 * tau) break;
  }
  s.tau_int = std::max<Real>(tau, 0.5);
  s.stderr_mean = std::sqrt(var / n * 2.0 * s.tau_int);
  return s;
}

SteadyStatistics steady_rate(std::span<const Real> t, std::span<const Real> x) {
  const std::size_t n = std::min(t.size(), x.size());
  std::vector<Real> rates;
  rates.reserve(n);
  for (std::size_t i = 0; i + 1 < n; ++i) rates.push_back((x[i + 1] - x[i]) / (t[i + 1] - t[i]));
  SteadyStatistics s = steady_statistics(rates);
  s.samples = n;
  s.mean = n >= 2 ? (x[n - 1] - x[0]) / (t[n - 1] - t[0]) : std::numeric_limits<Real>::quiet_NaN();
  return s;
}

}  // namespace granheat
