#pragma once
// Steady-state statistics of a time series: the mean and its standard error
// accounting for autocorrelation, through the integrated autocorrelation
// time with Sokal's automatic window (tau_int = 1/2 + sum_{t=1}^{M} rho(t),
// M the smallest lag with M >= 5 tau_int(M)):
//   stderr = sqrt(var / n * 2 tau_int).
// For uncorrelated samples tau_int = 1/2 and stderr = std / sqrt(n).
#include <span>

#include "granheat/core/types.hpp"

namespace granheat {

struct SteadyStatistics {
  std::size_t samples = 0;
  Real mean = 0, std = 0, stderr_mean = 0, tau_int = 0.5;  // tau in samples
};

SteadyStatistics steady_statistics(std::span<const Real> x);

}  // namespace granheat
