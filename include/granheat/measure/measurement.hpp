#pragma once
// One measurement of the state (PHYSICS.md 3): stresses split into normal,
// tangential and kinetic parts, the conductance-sum conductivity, coordination
// (with and without rattlers), solid fraction, energies, and the shear-plane
// eigen-analysis.
//
// Conventions: sigma = sigma^n + sigma^t is the contact stress of eq. 5
// (positive in compression), the quantity the cell height holds at the
// target; the kinetic part (1/V) sum m v' (x) v' with v' = v - gamma_dot
// (y - Ly/2) e_x is reported separately as sigma_kin. Rattlers: grains with
// fewer than 2 contacts, removed iteratively (a grain left with fewer than 2
// contacts among non-rattlers is a rattler too).
#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/measure/contact_sums.hpp"
#include "granheat/measure/heat_flux.hpp"
#include "granheat/measure/principal.hpp"
#include "granheat/state/particles.hpp"

namespace granheat {

struct Measurement {
  Real time = 0, strain = 0;
  Vec3 lengths = Vec3::Zero();
  Real shear_offset = 0;
  Real volume = 0, solid_fraction = 0;
  Real coordination = 0, coordination_nonrattler = 0, rattler_fraction = 0;
  Index contacts = 0;
  Real kinetic_energy = 0;  // peculiar translational + rotational
  Real elastic_energy = 0;  // stored in all contact springs
  Mat3 sigma = Mat3::Zero(), sigma_n = Mat3::Zero(), sigma_t = Mat3::Zero(), sigma_kin = Mat3::Zero();
  Mat3 k_sum = Mat3::Zero();
  ShearPlanePrincipal principal_sigma, principal_sigma_n, principal_k;
  ThermalMeasurement thermal;                  // fields == 0 when the thermal model is off
  Real external_work = 0, heat_generated = 0;  // cumulative energy budget (Simulation)
};

constexpr Index kRattlerContacts = 2;

// Coordination of the non-rattlers and their number (iterative rule above).
std::pair<Real, Real> nonrattler_coordination(std::size_t grains, const std::vector<std::pair<Index, Index>>& pairs);

// The grain sums run on `threads` OpenMP threads (parallel_sum: the same
// result on every run with a thread count, the serial one up to round-off).
Mat3 kinetic_stress(const Particles& p, const LeesEdwardsCell& cell, int threads = 1);

Measurement measure_state(const Particles& p, const LeesEdwardsCell& cell, const ContactSums& sums, Real time,
                          Real strain, int threads = 1);

}  // namespace granheat
