// Measurements (PHYSICS.md 3) on perfect lattices of equal spheres with a
// small uniform overlap, where the contact sums are known in closed form;
// plus the kinetic stress of a known velocity field and the rattler rule.
//
// Lattice of equal grains (diameter d), overlap dn, nearest-neighbour branch
// length l = d - dn, every bond carrying the same normal force
// F = E a dn, a = sqrt(d dn) (d_ij = d), conductance H = 2 a ks. Stress of
// eq. 5, sigma = (1/V) sum_c F l n n^T, with N Z / 2 contacts:
//   V sigma = (N/2) F l sum_{k in the Z neighbours} n_k n_k^T.
// and V k_sum = (N/2) H l^2 sum_k n_k n_k^T (eq. 8). Cubic symmetry makes
// sum_k n_k n_k^T = (Z/3) I, so
//   sigma = Z F l / (6 V_grain) I,   k_sum = Z H l^2 / (6 V_grain) I,
// with V_grain = V / N the cell volume per grain.
//   simple cubic: Z = 6,  V_grain = l^3        -> sigma = F / l^2,        k = H / l
//   FCC:          Z = 12, V_grain = l^3 / sqrt2 -> sigma = 2 sqrt2 F / l^2, k = 2 sqrt2 H / l
// (SC: k = 2 a ks / l, PHYSICS.md 5's "2 ks a / d" with l = d - dn.)
// No relative motion: the tangential stress is exactly zero.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "granheat/contact/conduction.hpp"
#include "granheat/measure/contact_sums.hpp"
#include "granheat/measure/measurement.hpp"
#include "test_support.hpp"

namespace granheat {
namespace {

struct LatticeCase {
  Particles p;
  LeesEdwardsCell cell;
  int z = 0;
  Real l = 0, vgrain = 0;
};

Measurement measure(const LatticeCase& c, ContactPassTotals* totals = nullptr, Real E = 1.0, Real zeta = 0.3) {
  Particles p = c.p;
  NeighborList list;
  ContactTable table;
  test::build_table(p, c.cell, list, table);
  ContactSums sums;
  const ContactModel model = contact_model_from({.youngs_modulus = E}, zeta);
  const ContactPassTotals t = compute_contact_forces(p, c.cell, table, model, 0.0, sums);
  if (totals) *totals = t;
  return measure_state(p, c.cell, sums, 1.5, 0.25);
}

LatticeCase simple_cubic_case(int n, Real d, Real overlap, Real shear_offset_bonds = 0) {
  LatticeCase c;
  c.l = d - overlap;
  c.p = test::simple_cubic(n, c.l, d);
  c.cell = LeesEdwardsCell(Vec3::Constant(n * c.l), 0.0);
  c.cell.set_shear_offset(shear_offset_bonds * c.l);  // a lattice translation: still a perfect lattice
  c.z = 6;
  c.vgrain = c.l * c.l * c.l;
  return c;
}

LatticeCase fcc_case(int n, Real d, Real overlap, Real shear_offset_cubes = 0) {
  LatticeCase c;
  c.l = d - overlap;
  const Real ac = std::numbers::sqrt2 * c.l;
  c.p = test::face_centred_cubic(n, ac, d);
  c.cell = LeesEdwardsCell(Vec3::Constant(n * ac), 0.0);
  c.cell.set_shear_offset(shear_offset_cubes * ac);
  c.z = 12;
  c.vgrain = ac * ac * ac / 4.0;
  return c;
}

// Simple cubic lattice rotated about z by atan(3/4) in a periodic 5l x 5l x
// n l cell (the rotated lattice vectors l(4,3,0)/5 and l(-3,4,0)/5 tile it:
// 4 u1 - 3 u2 = 5 l e_x, 3 u1 + 4 u2 = 5 l e_y): bonds cross the faces
// obliquely.
LatticeCase rotated_simple_cubic_case(int nz, Real d, Real overlap) {
  LatticeCase c;
  c.l = d - overlap;
  const Real l = c.l;
  const Vec3 u1(0.8 * l, 0.6 * l, 0), u2(-0.6 * l, 0.8 * l, 0);
  const Vec3 L(5 * l, 5 * l, nz * l);
  const Vec3 shift(0.13 * l, 0.21 * l, 0.5 * l);  // no grain on a face
  for (int k = 0; k < nz; ++k)
    for (int i = -12; i <= 12; ++i)
      for (int j = -12; j <= 12; ++j) {
        const Vec3 x = shift + i * u1 + j * u2 + Vec3(0, 0, k * l);
        if (x.x() >= 0 && x.x() < L.x() && x.y() >= 0 && x.y() < L.y()) test::add_grain(c.p, x, d);
      }
  c.cell = LeesEdwardsCell(L, 0.0);
  c.z = 6;
  c.vgrain = l * l * l;
  return c;
}

void expect_isotropic(const Mat3& t, Real value, Real tol, const char* what) {
  EXPECT_NEAR(t(0, 0) / value, 1.0, tol) << what;
  EXPECT_NEAR(t(1, 1) / value, 1.0, tol) << what;
  EXPECT_NEAR(t(2, 2) / value, 1.0, tol) << what;
  EXPECT_LT((t - t.transpose()).norm(), tol * value) << what;
  EXPECT_LT((t - Mat3(t.diagonal().asDiagonal())).norm(), tol * value) << what;
}

void check_lattice(const LatticeCase& c, Real d, Real overlap) {
  SCOPED_TRACE(::testing::Message() << "grains " << c.p.size() << " d " << d << " overlap " << overlap << " offset "
                                    << c.cell.shear_offset());
  const Real E = 1.0, ks = 1.0;
  const Real a = std::sqrt(d * overlap);
  const Real F = E * a * overlap;
  const Real H = 2.0 * a * ks;
  const Real sigma = c.z * F * c.l / (6.0 * c.vgrain);
  const Real k = c.z * H * c.l * c.l / (6.0 * c.vgrain);
  ContactPassTotals totals;
  const Measurement m = measure(c, &totals, E);
  const auto n = static_cast<Real>(c.p.size());
  ASSERT_NEAR(m.volume / (n * c.vgrain), 1.0, 1e-12) << "lattice and cell disagree";
  EXPECT_EQ(m.contacts, static_cast<Index>(c.p.size()) * c.z / 2);
  EXPECT_DOUBLE_EQ(m.coordination, c.z);
  EXPECT_DOUBLE_EQ(m.coordination_nonrattler, c.z);
  EXPECT_EQ(m.rattler_fraction, 0.0);
  EXPECT_NEAR(m.solid_fraction, std::numbers::pi * d * d * d / 6.0 / c.vgrain, 1e-12);
  expect_isotropic(m.sigma, sigma, 1e-12, "sigma");
  expect_isotropic(m.sigma_n, sigma, 1e-12, "sigma_n");
  EXPECT_LT(m.sigma_t.norm(), 1e-15 * sigma);
  expect_isotropic(m.k_sum, k, 1e-12, "k_sum");
  EXPECT_LT(m.sigma_kin.norm(), 1e-300);  // grains at rest
  // The contact pass's own totals (used by the Ly control).
  EXPECT_NEAR(totals.virial_yy / m.volume / sigma, 1.0, 1e-12);
  EXPECT_NEAR(totals.virial_trace / (3.0 * m.volume) / sigma, 1.0, 1e-12);
  // Elastic energy: (2/5) F dn per contact.
  EXPECT_NEAR(m.elastic_energy / (m.contacts * 0.4 * F * overlap), 1.0, 1e-12);
  // Shear-plane eigen-analysis: equal eigenvalues, equal to zz.
  for (const auto& [pr, v] :
       {std::pair{m.principal_sigma, sigma}, std::pair{m.principal_sigma_n, sigma}, std::pair{m.principal_k, k}}) {
    EXPECT_NEAR(pr.major / v, 1.0, 1e-12);
    EXPECT_NEAR(pr.minor / v, 1.0, 1e-12);
    EXPECT_NEAR(pr.zz / v, 1.0, 1e-12);
  }
  // Isotropic: invariant under any rotation, full 3D eigenvalues equal.
  std::mt19937_64 rng(1);
  std::normal_distribution<Real> g;
  for (int t = 0; t < 10; ++t) {
    const Mat3 R = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
    const Mat3 rs = R * m.sigma * R.transpose();
    EXPECT_LT((rs - m.sigma).norm(), 1e-12 * sigma);
    const ShearPlanePrincipal pr = shear_plane_principal(R * m.k_sum * R.transpose());
    EXPECT_NEAR(pr.major / k, 1.0, 1e-12);
    EXPECT_NEAR(pr.minor / k, 1.0, 1e-12);
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> es(m.sigma);
  EXPECT_NEAR(es.eigenvalues().minCoeff() / es.eigenvalues().maxCoeff(), 1.0, 1e-12);
}

TEST(LatticeMeasurements, SimpleCubicContactSumsMatchAnalytic) {
  for (const Real overlap : {1e-3, 1e-2})
    for (const int n : {3, 4}) check_lattice(simple_cubic_case(n, 1.0, overlap), 1.0, overlap);
  // A larger, non-unit diameter.
  check_lattice(simple_cubic_case(4, 2.5, 0.02), 2.5, 0.02);
}

TEST(LatticeMeasurements, SimpleCubicWithLeesEdwardsOffset) {
  // An offset of a whole number of bonds keeps the lattice perfect through
  // the sheared boundary.
  for (const Real bonds : {1.0, 2.0, 3.0}) check_lattice(simple_cubic_case(4, 1.0, 5e-3, bonds), 1.0, 5e-3);
}

TEST(LatticeMeasurements, RotatedSimpleCubicSameAsAligned) {
  const LatticeCase c = rotated_simple_cubic_case(3, 1.0, 1e-2);
  ASSERT_EQ(c.p.size(), 75u);  // 25 per layer
  check_lattice(c, 1.0, 1e-2);
  // Same eigenvalues as the aligned lattice (the stress is orientation-free).
  const Measurement rotated = measure(c);
  const Measurement aligned = measure(simple_cubic_case(3, 1.0, 1e-2));
  EXPECT_NEAR(rotated.principal_sigma.major / aligned.principal_sigma.major, 1.0, 1e-12);
  EXPECT_NEAR(rotated.principal_k.minor / aligned.principal_k.minor, 1.0, 1e-12);
}

TEST(LatticeMeasurements, FccContactSumsMatchAnalytic) {
  for (const Real overlap : {1e-3, 1e-2}) check_lattice(fcc_case(3, 1.0, overlap), 1.0, overlap);
  check_lattice(fcc_case(3, 1.0, 1e-2, 1.0), 1.0, 1e-2);  // offset of one cube edge
  check_lattice(fcc_case(2, 1.5, 1e-2), 1.5, 1e-2);       // smallest cell: 2 cubes of ~2.1
}

TEST(LatticeMeasurements, ConductanceOfUnlikeGrains) {
  // Checkerboard simple cubic with ks = 1 and 3: every bond joins unlike
  // grains, H = 4 a ks_i ks_j / (ks_i + ks_j) = 3 a, k = H / l.
  const Real d = 1.0, overlap = 1e-2, l = d - overlap;
  LatticeCase c = simple_cubic_case(4, d, overlap);
  for (std::size_t g = 0; g < c.p.size(); ++g) {
    const Vec3 idx = (c.p.position[g] / l).array().floor();
    c.p.conductivity[g] = (static_cast<int>(idx.sum()) % 2 == 0) ? 1.0 : 3.0;
  }
  const Real a = std::sqrt(d * overlap);
  EXPECT_DOUBLE_EQ(contact::conductance(a, 1.0, 3.0), 3.0 * a);
  EXPECT_DOUBLE_EQ(contact::conductance(a, 2.0, 2.0), 2.0 * a * 2.0);
  const Measurement m = measure(c);
  expect_isotropic(m.k_sum, 3.0 * a / l, 1e-12, "k_sum unlike");
}

TEST(LatticeMeasurements, KineticStressOfKnownVelocityField) {
  // Mean shear flow plus a checkerboard peculiar velocity +-u w and spins:
  // sigma_kin = (1/V) sum m u^2 w w^T (the flow is removed exactly), kinetic
  // energy = sum (m u^2 / 2 + I |omega|^2 / 2). Without normal damping the
  // contact stress is that of the static lattice (dt = 0: no tangential
  // history from the motion).
  const Real d = 1.0, overlap = 1e-2, l = d - overlap;
  LatticeCase c = simple_cubic_case(4, d, overlap);
  const Real rate = 0.2;
  c.cell.set_shear_rate(rate);
  const Vec3 w = Vec3(0.3, -0.2, 0.5);
  const Real u = 0.01;
  Real expect_ke = 0;
  Mat3 expect = Mat3::Zero();
  for (std::size_t g = 0; g < c.p.size(); ++g) {
    const Vec3 idx = (c.p.position[g] / l).array().floor();
    const Real sign = (static_cast<int>(idx.sum()) % 2 == 0) ? 1.0 : -1.0;
    c.p.velocity[g] = sign * u * w;
    c.p.velocity[g].x() += rate * (c.p.position[g].y() - 0.5 * c.cell.lengths().y());
    c.p.angular_velocity[g] = Vec3(0.0, 0.0, 0.02 * sign);
    expect += c.p.mass[g] * u * u * w * w.transpose();
    expect_ke += 0.5 * c.p.mass[g] * u * u * w.squaredNorm() + 0.5 * c.p.inertia[g] * 0.02 * 0.02;
  }
  expect /= c.cell.volume();
  const Measurement m = measure(c, nullptr, 1.0, 0.0);
  EXPECT_LT((m.sigma_kin - expect).norm(), 1e-12 * expect.norm());
  EXPECT_LT((kinetic_stress(c.p, c.cell) - expect).norm(), 1e-12 * expect.norm());
  EXPECT_NEAR(m.kinetic_energy / expect_ke, 1.0, 1e-12);
  // Inertia of a solid sphere m d^2 / 10 enters the kinetic energy.
  EXPECT_DOUBLE_EQ(c.p.inertia[0], c.p.mass[0] * d * d / 10.0);
  EXPECT_NEAR(m.sigma_n(1, 1) * l * l / (std::sqrt(d * overlap) * overlap), 1.0, 1e-12);
}

TEST(LatticeMeasurements, RattlersAreExcluded) {
  // Simple cubic lattice plus a small grain in the centre of one lattice
  // cube (touching nothing) and a grain wedged against a single lattice grain:
  // both are rattlers (fewer than 2 contacts).
  const Real d = 1.0, overlap = 1e-2, l = d - overlap;
  LatticeCase c = simple_cubic_case(4, d, overlap);
  const std::size_t n = c.p.size();
  // Centre of a lattice cube: 0.857 from its 8 corners, beyond (1 + 0.5) / 2.
  test::add_grain(c.p, l * Vec3(2.0, 2.0, 2.0), 0.5);
  // Touching exactly one lattice grain: 0.7 from the grain at (0.5, 0.5, 0.5) l
  // along the diagonal of its cube (0.82 from the next nearest).
  test::add_grain(c.p, l * Vec3(0.5, 0.5, 0.5) + 0.7 * Vec3(1, 1, 1).normalized(), 0.5);
  const Measurement m = measure(c);
  EXPECT_EQ(m.contacts, static_cast<Index>(3 * n + 1));
  EXPECT_NEAR(m.rattler_fraction, 2.0 / static_cast<Real>(n + 2), 1e-15);
  EXPECT_NEAR(m.coordination, 2.0 * (3 * n + 1) / static_cast<Real>(n + 2), 1e-12);
  EXPECT_NEAR(m.coordination_nonrattler, 6.0, 1e-12);
  // Iterative rule: a chain hanging off a rattler is removed too.
  const std::vector<std::pair<Index, Index>> chain = {{0, 1}, {1, 2}, {2, 0}, {2, 3}, {3, 4}};
  const auto [z, kept] = nonrattler_coordination(5, chain);
  EXPECT_EQ(kept, 3.0);
  EXPECT_DOUBLE_EQ(z, 2.0);
}

}  // namespace
}  // namespace granheat
