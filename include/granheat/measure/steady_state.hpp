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

// The rate of a cumulative quantity x(t) (a total since the start of the
// run, whose mean over a window means nothing) over the window's samples:
//   mean = (x_last - x_first) / (t_last - t_first),
// the time-weighted mean of the per-interval rates
// r_i = (x_{i+1} - x_i) / (t_{i+1} - t_i); std, tau_int and stderr_mean are
// those of the r_i (the standard error of their mean, which is the rate for
// rows equally spaced in time); samples counts the window's rows. Fewer
// than two rows give NaN.
SteadyStatistics steady_rate(std::span<const Real> t, std::span<const Real> x);

}  // namespace granheat
