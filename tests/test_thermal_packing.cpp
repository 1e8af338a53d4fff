// Direct conductivity of lattices and of a jammed packing prepared by the
// mechanics core (PHYSICS.md 5): k_direct = k_sum on lattices, the
// minimum-dissipation bound on the random packing, agreement of the three
// integrators, the stiff case, and invariance under a Lees-Edwards offset
// shift that leaves the periodic structure unchanged.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <ostream>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "granheat/core/error.hpp"
#include "thermal_support.hpp"

namespace granheat {
namespace {

using thermal_test::contact_sums_k;
using thermal_test::frozen;
using thermal_test::Lattice;
using thermal_test::no_advection;
using thermal_test::small_config;
using thermal_test::steady_measure;

// Long enough for the slowest mode of the packing's network to die out.
constexpr Real kLongTime = 300.0;

Real relative(const Mat3& a, const Mat3& b) { return (a - b).norm() / b.norm(); }

Real spread(const Real* v, std::size_t n) {
  const auto [lo, hi] = std::minmax_element(v, v + n);
  return *hi - *lo;
}

// --------------------------------------------------------------- lattices
//
// Every grain of a simple cubic, BCC or FCC lattice is a centre of symmetry
// of its contacts, so the G . r_c flows into it cancel, the steady theta is
// uniform and k_direct = k_sum exactly (PHYSICS.md 5). Closed forms with
// nearest-neighbour distance l, conductance H = 2 a ks and Z contacts per
// grain along unit vectors n (sum n n^T = Z/3 I), grain density N/V:
//   k = (N/V) (1/2) (Z/3) H l^2 I
//   SC  (Z = 6,  N/V = 1/l^3):              k = H / l   (= 2 ks a / l ~ 2 ks a / d)
//   BCC (Z = 8,  N/V = 3 sqrt3 / (4 l^3)):  k = sqrt(3) H / l
//   FCC (Z = 12, N/V = sqrt2 / l^3):        k = 2 sqrt(2) H / l

struct LatticeCase {
  const char* name;
  Lattice (*build)(int, Real, Real);
  int cells;
  Real contacts_per_grain;  // Z / 2
  Real factor;              // k l / H
};
// What gtest prints for the parameter (instead of its raw bytes).
void PrintTo(const LatticeCase& c, std::ostream* os) { *os << c.name << " lattice, " << c.cells << "^3 cells"; }

class ThermalLattice : public ::testing::TestWithParam<LatticeCase> {};

TEST_P(ThermalLattice, DirectConductivityEqualsConductanceSum) {
  const LatticeCase& lc = GetParam();
  const Real d = 1.0, dn = 0.01;
  const Lattice lat = lc.build(lc.cells, d, dn);
  const std::size_t n = lat.particles.size();
  Simulation sim(small_config(static_cast<std::int64_t>(n)), lat.particles, lat.cell);
  const ThermalNetwork& net = sim.thermal_network();
  ASSERT_EQ(static_cast<Real>(net.size()), lc.contacts_per_grain * static_cast<Real>(n));

  const Real a = std::sqrt(d * dn);  // pair diameter d for equal grains
  const Real h = 2.0 * a * 1.0;      // H = 2 a ks
  for (Real hc : net.conductance) ASSERT_NEAR(hc, h, 1e-14);
  const Real k_closed = lc.factor * h / lat.spacing;

  const Mat3 k_sum = contact_sums_k(sim);
  // Initial theta = -G . x is far from uniform: the solve has work to do.
  ASSERT_GT(spread(sim.thermal().field(0), n), 1.0);
  const ThermalMeasurement m = steady_measure(sim);
  ASSERT_TRUE(m.tensor);
  EXPECT_LT(relative(m.k_direct, k_sum), 1e-10) << "k_direct\n" << m.k_direct << "\nk_sum\n" << k_sum;
  EXPECT_LT(relative(m.k_direct, k_closed * Mat3::Identity()), 1e-10) << m.k_direct;
  EXPECT_LT(relative(k_sum, k_closed * Mat3::Identity()), 1e-12);
  for (std::size_t f = 0; f < 3; ++f) EXPECT_LT(spread(sim.thermal().field(f), n), 1e-11) << "field " << f;
}

INSTANTIATE_TEST_SUITE_P(
    ThermalCubic, ThermalLattice,
    ::testing::Values(LatticeCase{"SimpleCubic", thermal_test::simple_cubic, 4, 3.0, 1.0},
                      LatticeCase{"BodyCentredCubic", thermal_test::body_centred_cubic, 3, 4.0, std::sqrt(3.0)},
                      LatticeCase{"FaceCentredCubic", thermal_test::face_centred_cubic, 3, 6.0, 2.0 * std::sqrt(2.0)}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(ThermalLatticeSimpleCubic, ConductivityIsTwoKsAOverD) {
  const Real d = 1.0, dn = 0.004, ks = 1.0;
  const Lattice lat = thermal_test::simple_cubic(4, d, dn);
  Simulation sim(small_config(64), lat.particles, lat.cell);
  const ThermalMeasurement m = steady_measure(sim);
  const Real a = std::sqrt(d * dn);
  // Exactly 2 ks a / l with l = d - dn the spacing, i.e. 2 ks a / d to O(dn/d).
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m.k_direct(i, i), 2.0 * ks * a / lat.spacing, 1e-12);
    EXPECT_NEAR(m.k_direct(i, i), 2.0 * ks * a / d, 1.01 * dn / d * m.k_direct(i, i));
    for (int j = 0; j < 3; ++j) {
      if (j != i) {
        EXPECT_NEAR(m.k_direct(i, j), 0.0, 1e-13);
      }
    }
  }
}

// -------------------------------------------------- Lees-Edwards offsets
//
// What is invariant: a frozen periodic packing is an infinite periodic
// structure, and the Lees-Edwards cell with offset s is the choice of the
// lattice of periods {(Lx,0,0), (s,Ly,0), (0,0,Lz)}. The steady periodic
// field and the flux per volume (k_direct) are properties of the infinite
// structure, so changing s by a translation that maps the structure onto
// itself leaves k_direct unchanged, even though the cell's contact list
// (which grain touches which across the y boundary) changes. A generic
// change of s is not such a symmetry: it moves the images above and below
// against the cell and makes and breaks contacts (see the half-spacing cut
// below), so no invariance is claimed for it.

// Simple cubic with spacing l: offsets s = m l map the lattice onto
// itself; s = l/2 cuts every contact across the y boundary, and the steady
// k_yy drops to zero while k_sum only loses those contacts.
TEST(ThermalLeesEdwards, SimpleCubicOffsetByWholeSpacingsAndTheHalfSpacingCut) {
  const Lattice lat = thermal_test::simple_cubic(4, 1.0, 0.01);
  const Real k_closed = 2.0 * 0.1 / lat.spacing;
  for (int m = 0; m < 4; ++m) {
    LeesEdwardsCell cell = lat.cell;
    cell.set_shear_offset(m * lat.spacing);
    Simulation sim(small_config(64), lat.particles, cell);
    EXPECT_EQ(sim.thermal_network().size(), 3u * 64u) << "offset " << m;
    const ThermalMeasurement k = steady_measure(sim);
    EXPECT_LT(relative(k.k_direct, k_closed * Mat3::Identity()), 1e-10) << "offset " << m << "\n" << k.k_direct;
  }
  LeesEdwardsCell cut = lat.cell;
  cut.set_shear_offset(0.5 * lat.spacing);
  Simulation sim(small_config(64), lat.particles, cut);
  EXPECT_EQ(sim.thermal_network().size(), 3u * 64u - 16u);  // the 4 x 4 columns lose their boundary contact
  const Mat3 k_sum = contact_sums_k(sim);
  const ThermalMeasurement k = steady_measure(sim);
  EXPECT_NEAR(k_sum(1, 1), 0.75 * k_closed, 1e-12);
  EXPECT_NEAR(k.k_direct(1, 1), 0.0, 1e-12);  // no path crosses the boundary: no steady flux along y
  EXPECT_NEAR(k.k_direct(0, 0), k_closed, 1e-12);
  EXPECT_NEAR(k.k_direct(2, 2), k_closed, 1e-12);
}

// A sheared random packing (offset s0 a generic fraction of Lx0),
// replicated three times along x: the cell (3 Lx0, Ly, Lz) with offset
// s0 + m Lx0 describes the same infinite structure for m = 0, 1, 2 (its
// periods are periods of the original), while the pairs across the y
// boundary connect different copies. k_direct must equal the original's.
// A rigid translation of all grains (re-wrapped through the Lees-Edwards
// boundary) is the other exact symmetry checked.
TEST(ThermalLeesEdwards, DirectConductivityDependsOnlyOnThePeriodicStructure) {
  const thermal_test::Packing& base = thermal_test::sheared_packing();
  const Real lx = base.cell.lengths().x();
  ASSERT_GT(base.cell.shear_offset(), 0.3 * lx);
  const Config config = small_config(base.config.grains.count);
  Simulation original = frozen(base, config);
  const Mat3 k_sum0 = contact_sums_k(original);
  const ThermalMeasurement k0 = steady_measure(original);
  ASSERT_TRUE(k0.tensor);
  const std::size_t contacts0 = original.thermal_network().size();

  thermal_test::Packing wide = base;
  wide.particles = Particles{};
  for (int copy = 0; copy < 3; ++copy)
    for (std::size_t i = 0; i < base.particles.size(); ++i) {
      const Particles& p = base.particles;
      wide.particles.add(p.position[i] + copy * lx * Vec3::UnitX(), p.diameter[i], base.config.material.density,
                         p.conductivity[i], base.config.material.heat_capacity);
    }
  std::set<std::pair<Index, Index>> pairs_at_s0;
  for (int m = 0; m < 3; ++m) {
    wide.cell = base.cell;
    wide.cell.set_lengths(Vec3(3 * lx, base.cell.lengths().y(), base.cell.lengths().z()));
    wide.cell.set_shear_offset(base.cell.shear_offset() + m * lx);
    Simulation sim = frozen(wide, config);
    const ThermalNetwork& net = sim.thermal_network();
    EXPECT_EQ(net.size(), 3 * contacts0) << "offset + " << m << " Lx0";
    std::set<std::pair<Index, Index>> pairs;
    for (std::size_t c = 0; c < net.size(); ++c) pairs.emplace(net.first[c], net.second[c]);
    if (m == 0) {
      pairs_at_s0 = pairs;
    } else {
      EXPECT_NE(pairs, pairs_at_s0) << "the offset shift must change the cell's contact list";
    }
    EXPECT_LT(relative(contact_sums_k(sim), k_sum0), 1e-12) << "offset + " << m << " Lx0";
    const ThermalMeasurement k = steady_measure(sim);
    EXPECT_LT(relative(k.k_direct, k0.k_direct), 1e-10) << "offset + " << m << " Lx0\n"
                                                        << k.k_direct << "\n"
                                                        << k0.k_direct;
  }

  // Rigid translation, with every grain wrapped back into the cell.
  thermal_test::Packing moved = base;
  const Vec3 shift(0.31 * lx, 0.57 * base.cell.lengths().y(), -0.23 * base.cell.lengths().z());
  int crossed = 0;
  for (std::size_t i = 0; i < moved.particles.size(); ++i) {
    Vec3& x = moved.particles.position[i];
    x += shift;
    if (x.y() >= moved.cell.lengths().y()) ++crossed;
    moved.cell.wrap(x, moved.particles.velocity[i]);
  }
  ASSERT_GT(crossed, 0);
  Simulation translated = frozen(moved, config);
  EXPECT_EQ(translated.thermal_network().size(), contacts0);
  EXPECT_LT(relative(steady_measure(translated).k_direct, k0.k_direct), 1e-10);
}

// ----------------------------------------------------------- jammed packing

// The Dirichlet (minimum-dissipation) principle: the steady field minimises
// the dissipation (1/V) sum H (T_j - T_i)^2 over periodic theta, and that
// minimum is G . k_direct G; theta = 0 (the affine field) gives G . k_sum G.
// So k_direct is symmetric positive definite and k_sum - k_direct is
// positive semi-definite, strictly positive for a random packing.
TEST(ThermalJammedPacking, SteadyDirectConductivityObeysTheMinimumDissipationBound) {
  const thermal_test::Packing& packing = thermal_test::jammed_packing();
  Simulation sim = frozen(packing, small_config(packing.config.grains.count));
  const ThermalNetwork& net = sim.thermal_network();
  const std::size_t n = sim.particles().size();
  const Mat3 k_sum = contact_sums_k(sim);
  EXPECT_LT(relative(thermal_test::network_k_sum(net, sim.cell().volume()), k_sum), 1e-12);

  // Rattlers: the network has floating pieces (grains without contacts at least).
  const std::vector<Index> roots = thermal_test::cluster_roots(n, net);
  const std::size_t clusters = std::set<Index>(roots.begin(), roots.end()).size();
  std::vector<int> degree(n, 0);
  for (std::size_t c = 0; c < net.size(); ++c) ++degree[net.first[c]], ++degree[net.second[c]];
  const auto isolated = static_cast<std::size_t>(std::count(degree.begin(), degree.end(), 0));
  ASSERT_GT(clusters, 1u);
  ASSERT_GT(isolated, 0u);
  const ThermalState before = sim.thermal();

  const ThermalMeasurement m = steady_measure(sim);
  ASSERT_TRUE(m.tensor);
  const ThermalState& s = sim.thermal();
  EXPECT_LT(thermal_test::steady_residual(s, net, sim.particles().position), 1e-13);
  for (std::size_t i = 0; i < n; ++i) {
    if (degree[i] != 0) continue;
    for (std::size_t f = 0; f < 3; ++f) EXPECT_EQ(s.field(f)[i], before.field(f)[i]);  // untouched
  }

  const Mat3& k = m.k_direct;
  EXPECT_LT((k - k.transpose()).norm(), 1e-10 * k.norm()) << k;
  const Mat3 sym = 0.5 * (k + k.transpose());
  const Eigen::Vector3d eig_direct = Eigen::SelfAdjointEigenSolver<Mat3>(sym).eigenvalues();
  const Eigen::Vector3d eig_sum = Eigen::SelfAdjointEigenSolver<Mat3>(k_sum).eigenvalues();
  const Eigen::Vector3d eig_gap = Eigen::SelfAdjointEigenSolver<Mat3>(k_sum - sym).eigenvalues();
  EXPECT_GT(eig_direct.minCoeff(), 0.0);
  EXPECT_GT(eig_gap.minCoeff(), 1e-3 * eig_sum.maxCoeff());  // strictly below k_sum

  // Many random directions G.
  std::mt19937_64 rng(5);
  Real lo = 1, hi = 0;
  for (int t = 0; t < 500; ++t) {
    const Vec3 g = thermal_test::random_unit(rng);
    const Real ratio = g.dot(k * g) / g.dot(k_sum * g);
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
  }
  EXPECT_GT(lo, 0.0);
  EXPECT_LT(hi, 1.0 - 1e-3);
  // The minimum is the dissipation of the steady field itself.
  for (std::size_t f = 0; f < 3; ++f)
    EXPECT_NEAR(thermal_test::dissipation(s, net, f, sim.cell().volume()), k(f, f), 1e-10 * k(f, f));
  std::cout << "[ jammed  ] " << n << " grains, " << net.size() << " contacts, " << clusters << " clusters ("
            << isolated << " grains without contacts); eigenvalues k_direct " << eig_direct.transpose() << ", k_sum "
            << eig_sum.transpose() << "; G.k_direct.G / G.k_sum.G in [" << lo << ", " << hi << "]\n";
}

// From the uniform initial temperature, CVODE and explicit over a long
// time reach the steady field (each cluster keeps its heat, as the steady
// solver does), hence the same k_direct.
TEST(ThermalJammedPacking, IntegratorsReachTheSteadyConductivity) {
  const thermal_test::Packing& packing = thermal_test::jammed_packing();
  const Config config = small_config(packing.config.grains.count);
  Simulation sim = frozen(packing, config);
  const ThermalState initial = sim.thermal();
  const ThermalMeasurement steady = steady_measure(sim);
  const ThermalState steady_state = sim.thermal();
  const Real t_long = kLongTime;

  sim.thermal() = initial;
  CvodeThermalIntegrator cvode(1e-9, 1e-12);
  cvode.advance(sim.thermal(), sim.thermal_network(), sim.particles().position, no_advection(), t_long);
  const ThermalMeasurement by_cvode = sim.measure_thermal();
  EXPECT_LT(relative(by_cvode.k_direct, steady.k_direct), 1e-6);
  for (std::size_t k = 0; k < initial.theta.size(); ++k)
    ASSERT_NEAR(sim.thermal().theta[k], steady_state.theta[k], 1e-6);

  sim.thermal() = initial;
  ExplicitThermalIntegrator explicit_integrator;
  const Real dt = sim.time_step();
  for (Real t = 0; t < t_long; t += 100 * dt)
    explicit_integrator.advance(sim.thermal(), sim.thermal_network(), sim.particles().position, no_advection(),
                                100 * dt);
  const ThermalMeasurement by_explicit = sim.measure_thermal();
  EXPECT_LT(relative(by_explicit.k_direct, steady.k_direct), 1e-8);
  for (std::size_t k = 0; k < initial.theta.size(); ++k)
    ASSERT_NEAR(sim.thermal().theta[k], steady_state.theta[k], 1e-8);
  std::cout << "[ jammed  ] to t = " << t_long << ": cvode " << cvode.stats().steps << " steps, explicit "
            << explicit_integrator.stats().steps << " sub-steps (stable step "
            << explicit_stable_step(initial, sim.thermal_network()) << ")\n";
}

// ---------------------------------------------------------------- stiff
//
// Every fifth grain gets 1e-6 of its heat capacity: the Gershgorin bound
// drops by 1e6, the steady field does not change at all (C does not enter
// it), CVODE (implicit BDF) reaches it in a handful of steps, explicit with
// a fixed sub-step count above the bound is refused, and explicit with
// automatic sub-cycling stays stable and accurate (and obeys the discrete
// maximum principle on a gradient-free field).
TEST(ThermalStiff, TinyCapacitiesAreStiffForExplicitButNotForCvode) {
  const thermal_test::Packing& packing = thermal_test::jammed_packing();
  const Config config = small_config(packing.config.grains.count);
  Simulation sim = frozen(packing, config);
  const ThermalNetwork& net = sim.thermal_network();
  const std::vector<Vec3>& x = sim.particles().position;
  const Real stable_normal = explicit_stable_step(sim.thermal(), net);
  Simulation normal = frozen(packing, config);
  const ThermalMeasurement reference = steady_measure(normal);  // normal capacities

  ThermalState stiff = sim.thermal();
  for (std::size_t i = 0; i < stiff.grains; i += 5) stiff.capacity[i] *= 1e-6;
  const Real stable = explicit_stable_step(stiff, net);
  EXPECT_LT(stable, 1e-5 * stable_normal);

  {  // steady: independent of the capacities
    ThermalState s = stiff;
    SteadyThermalSolver steady;
    steady.advance(s, net, x, no_advection(), 1.0);
    sim.thermal() = s;
    EXPECT_LT(relative(sim.measure_thermal().k_direct, reference.k_direct), 1e-10);
  }
  const Real t_long = kLongTime;
  long cvode_steps = 0;
  {
    sim.thermal() = stiff;
    CvodeThermalIntegrator cvode(1e-9, 1e-12);
    cvode.advance(sim.thermal(), net, x, no_advection(), t_long);
    cvode_steps = cvode.stats().steps;
    EXPECT_LT(relative(sim.measure_thermal().k_direct, reference.k_direct), 1e-6);
    EXPECT_LT(static_cast<Real>(cvode_steps), 1e-4 * t_long / stable);
  }
  {  // a fixed sub-step count above the bound is refused, the state untouched
    ThermalState s = stiff;
    ExplicitThermalIntegrator fixed(100);
    const Real dt = 1000 * stable;
    EXPECT_THROW(fixed.advance(s, net, x, no_advection(), dt), NumericalError);
    EXPECT_EQ(s.theta, stiff.theta);
    ExplicitThermalIntegrator enough(1001);  // dt / 1001 below the bound: accepted
    EXPECT_NO_THROW(enough.advance(s, net, x, no_advection(), dt));
  }
  {  // automatic sub-cycling: stable, bounded, and agreeing with CVODE
    ThermalState e = stiff;
    // A fourth, gradient-free field with random values: forward Euler below
    // the Gershgorin bound makes each new theta_i a convex combination of
    // the old ones, so its maximum never grows and its minimum never drops.
    e.gradient.push_back(Vec3::Zero());
    e.theta.resize(4 * e.grains);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<Real> u(-1.0, 1.0);
    for (std::size_t i = 0; i < e.grains; ++i) e.field(3)[i] = u(rng);
    ThermalState c = e;
    Real amplitude = 0;
    for (Real v : e.theta) amplitude = std::max(amplitude, std::abs(v));
    ExplicitThermalIntegrator automatic;
    CvodeThermalIntegrator cvode(1e-10, 1e-13);
    const Real dt = 2e-4;
    const Real* free_field = e.field(3);
    Real top = *std::max_element(free_field, free_field + e.grains);
    Real bottom = *std::min_element(free_field, free_field + e.grains);
    for (int call = 0; call < 10; ++call) {
      automatic.advance(e, net, x, no_advection(), dt);
      cvode.advance(c, net, x, no_advection(), dt);
      const Real* now = e.field(3);
      const Real new_top = *std::max_element(now, now + e.grains);
      const Real new_bottom = *std::min_element(now, now + e.grains);
      EXPECT_LE(new_top, top);
      EXPECT_GE(new_bottom, bottom);
      top = new_top;
      bottom = new_bottom;
    }
    const long substeps = automatic.stats().max_substeps;
    EXPECT_GE(substeps, static_cast<long>(dt / stable));
    Real worst = 0;
    for (std::size_t k = 0; k < e.theta.size(); ++k) worst = std::max(worst, std::abs(e.theta[k] - c.theta[k]));
    // Forward Euler's global error on a mode of rate lambda is about
    // lambda^2 h t / 2 times its amplitude. The spectrum here is split: the
    // slow modes of the normal grains (lambda <= 2 / stable_normal) and the
    // stiff ones (lambda h = O(1)), which both forward Euler below the bound
    // and the exact solution have damped out long before t.
    const Real h = dt / static_cast<Real>(substeps), t = 10 * dt;
    const Real lambda = 2.0 / stable_normal;
    const Real first_order = 0.5 * lambda * lambda * h * t * amplitude;
    EXPECT_LT(worst, 10 * first_order + 1e-9);  // + CVODE's own error at rtol 1e-10
    std::cout << "[ stiff   ] stable step " << stable << " (normal " << stable_normal << "); to t = " << t_long
              << " cvode " << cvode_steps << " steps vs t / stable = " << t_long / stable << "; explicit "
              << automatic.stats().max_substeps << " sub-steps per call of " << dt << ", max |explicit - cvode| "
              << worst << " (first-order estimate " << first_order << ")\n";
  }
}

}  // namespace
}  // namespace granheat
