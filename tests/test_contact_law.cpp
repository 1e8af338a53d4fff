// Contact laws (PHYSICS.md 1) checked through the code's own contact pass:
// binary Hertz collisions (restitution, analytic contact time, energy),
// force/energy consistency, the Coulomb tangential spring (stick, slip,
// dissipation, rotation of the spring into the tangent plane), rolling and
// twist resistance, and Newton's third law / angular momentum balance.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "granheat/contact/restitution.hpp"
#include "granheat/integrate/velocity_verlet.hpp"
#include "granheat/measure/contact_sums.hpp"
#include "granheat/scenario/config.hpp"
#include "test_support.hpp"

namespace granheat {
namespace {

using test::add_grain;

// ----------------------------------------------------------- Hertz collision
//
// The code's law is Fn = E a dn = E d_ij^1/2 dn^3/2 with d_ij = 2 d_i d_j /
// (d_i + d_j) = 4 R* (R* = r_i r_j / (r_i + r_j)). Classical Hertz is
// Fn = (4/3) E* R*^1/2 dn^3/2, so the code's E corresponds to E* = 1.5 E.
// Undamped head-on collision, m* dn'' = -K dn^3/2 with K = E d_ij^1/2 and
// impact speed v: energy gives dn_max = (5 m* v^2 / (4 K))^(2/5) and
//   t_c = 2 (dn_max / v) int_0^1 du / sqrt(1 - u^5/2)
//       = 2 (dn_max / v) Gamma(2/5) Gamma(1/2) / (5/2 Gamma(9/10))
//       = 2.9432 dn_max / v = 2.868 (m*^2 / (R* E*^2 v))^(1/5).
// Below both forms are computed and checked against each other.
double hertz_collision_time(double E, double dij, double mstar, double v) {
  const double K = E * std::sqrt(dij);
  const double dn_max = std::pow(5.0 * mstar * v * v / (4.0 * K), 0.4);
  const double integral = std::tgamma(0.4) * std::tgamma(0.5) / (2.5 * std::tgamma(0.9));
  return 2.0 * integral * dn_max / v;
}

struct CollisionResult {
  double restitution = 0;       // -(v_rel after) / (v_rel before) along the line of centres
  double contact_time = 0;      // overlap > 0, ends interpolated
  double max_energy_error = 0;  // max |E(t) - E(0)| / E(0), E = kinetic + elastic
  double final_kinetic_ratio = 0;
  double peak_force = 0;  // largest normal force magnitude during the contact
};

// Head-on collision of grains of diameters d0, d1, relative speed v, through
// compute_contact_forces + velocity Verlet (half kick, drift, forces, half
// kick), in a large static cell. The grains start exactly touching.
CollisionResult collide(const ContactModel& model, double d0, double d1, double v, double dt) {
  Particles p;
  const double L = 20.0;
  const Vec3 centre = Vec3::Constant(0.5 * L);
  const Vec3 dir = Vec3(1.0, 2.0, -0.5).normalized();  // not along an axis
  const double reach = 0.5 * (d0 + d1);
  add_grain(p, centre - 0.5 * reach * dir, d0);
  add_grain(p, centre + 0.5 * reach * dir, d1);
  const double m0 = p.mass[0], m1 = p.mass[1];
  p.velocity[0] = v * m1 / (m0 + m1) * dir;  // centre of mass at rest
  p.velocity[1] = -v * m0 / (m0 + m1) * dir;
  LeesEdwardsCell cell(Vec3::Constant(L), 0.0);
  ContactTable table = test::table_of({{0, 1}});

  auto kinetic = [&] {
    double k = 0;
    for (std::size_t g = 0; g < 2; ++g)
      k += 0.5 * p.mass[g] * p.velocity[g].squaredNorm() + 0.5 * p.inertia[g] * p.angular_velocity[g].squaredNorm();
    return k;
  };
  const double e0 = kinetic();
  CollisionResult r;
  compute_contact_forces(p, cell, table, model, dt);
  double t = 0, t_start = 0, t_end = 0, prev_overlap = reach - (p.position[1] - p.position[0]).norm();
  bool started = false, ended = false;
  for (long step = 0; step < 10000000 && !ended; ++step) {
    half_kick(p, dt);
    drift(p, cell, dt);
    ContactSums sums;
    compute_contact_forces(p, cell, table, model, dt, sums);
    half_kick(p, dt);
    t += dt;
    const double overlap = reach - (p.position[1] - p.position[0]).norm();
    if (!started && overlap > 0) {
      started = true;
      t_start = t - dt * overlap / (overlap - prev_overlap);
    } else if (started && overlap <= 0) {
      ended = true;
      t_end = t - dt * overlap / (overlap - prev_overlap);
    }
    prev_overlap = overlap;
    r.peak_force = std::max(r.peak_force, p.force[1].norm());
    r.max_energy_error = std::max(r.max_energy_error, std::abs(kinetic() + sums.elastic_energy - e0) / e0);
  }
  EXPECT_TRUE(ended) << "the grains never separated";
  r.contact_time = t_end - t_start;
  r.restitution = (p.velocity[1] - p.velocity[0]).dot(dir) / v;
  r.final_kinetic_ratio = kinetic() / e0;
  return r;
}

TEST(ContactLawHertz, AnalyticCollisionTimeFormsAgree) {
  // The 2.87 form of the literature, with E* = 1.5 E and R* = d_ij / 4.
  for (const double dij : {1.0, 1.3}) {
    const double mstar = 0.37, v = 0.02, E = 2.5;
    const double Rstar = dij / 4.0, Estar = 1.5 * E;
    const double literature = 2.868 * std::pow(mstar * mstar / (Rstar * Estar * Estar * v), 0.2);
    EXPECT_NEAR(hertz_collision_time(E, dij, mstar, v) / literature, 1.0, 5e-4);
  }
}

TEST(ContactLawHertz, UndampedCollisionTimeMatchesHertz) {
  const ContactModel model = contact_model_from({.youngs_modulus = 1.0, .friction = 0.4}, 0.0);
  for (const auto& [d0, d1, v] : {std::tuple{1.0, 1.0, 0.05}, std::tuple{0.8, 1.2, 0.01}}) {
    Particles tmp;
    add_grain(tmp, Vec3::Zero(), d0);
    add_grain(tmp, Vec3::Zero(), d1);
    const double mstar = contact::reduced_mass(tmp.mass[0], tmp.mass[1]);
    const double tc = hertz_collision_time(1.0, contact::pair_diameter(d0, d1), mstar, v);
    const CollisionResult r = collide(model, d0, d1, v, tc / 4000.0);
    EXPECT_NEAR(r.contact_time / tc, 1.0, 1e-3) << "d0=" << d0 << " d1=" << d1;
    // Peak force: all kinetic energy stored, m* v^2 / 2 = (2/5) K dn_max^(5/2),
    // F_max = K dn_max^(3/2) with K = E d_ij^(1/2) (eq. 2).
    const double K = std::sqrt(contact::pair_diameter(d0, d1));
    const double dn_max = std::pow(5.0 * mstar * v * v / (4.0 * K), 0.4);
    EXPECT_NEAR(r.peak_force / (K * std::pow(dn_max, 1.5)), 1.0, 1e-3) << "d0=" << d0 << " d1=" << d1;
    EXPECT_NEAR(r.restitution, 1.0, 1e-4);
    EXPECT_NEAR(r.final_kinetic_ratio, 1.0, 1e-4);
  }
}

TEST(ContactLawHertz, UndampedEnergyConservedToSecondOrder) {
  const ContactModel model = contact_model_from({}, 0.0);
  const double v = 0.05, d = 1.0;
  const double tc = hertz_collision_time(1.0, d, 0.5, v);
  const CollisionResult coarse = collide(model, d, d, v, tc / 200.0);
  const CollisionResult fine = collide(model, d, d, v, tc / 400.0);
  // Velocity Verlet: energy error O(dt^2) during the contact.
  EXPECT_LT(coarse.max_energy_error, 1e-3);
  EXPECT_GT(coarse.max_energy_error / fine.max_energy_error, 3.0);
  EXPECT_LT(fine.max_energy_error, 0.35 * coarse.max_energy_error);
}

class ContactLawRestitution : public ::testing::TestWithParam<double> {};

TEST_P(ContactLawRestitution, BinaryCollisionReturnsConfiguredRestitution) {
  const double e = GetParam();
  // Through the config path: material.restitution -> derived zeta -> model.
  const Config config = parse_config("", {"material.restitution=" + std::to_string(e)});
  const DerivedParameters derived = derive_parameters(config);
  EXPECT_DOUBLE_EQ(derived.damping_ratio, contact::hertz_damping_ratio(e));
  const ContactModel model = contact_model_from(config.material, derived.damping_ratio);
  // Hertz with eta ~ kn^1/2 is scale-free: the same e for every speed and size.
  for (const auto& [d0, d1, v] : {std::tuple{1.0, 1.0, 0.05}, std::tuple{0.8, 1.2, 0.005}}) {
    Particles tmp;
    add_grain(tmp, Vec3::Zero(), d0);
    add_grain(tmp, Vec3::Zero(), d1);
    const double tc =
        hertz_collision_time(1.0, contact::pair_diameter(d0, d1), contact::reduced_mass(tmp.mass[0], tmp.mass[1]), v);
    const CollisionResult r = collide(model, d0, d1, v, tc / 4000.0);
    EXPECT_NEAR(r.restitution, e, 1e-3) << "d0=" << d0 << " d1=" << d1 << " v=" << v;
    EXPECT_NEAR(r.final_kinetic_ratio, e * e, 2e-3);
  }
}

INSTANTIATE_TEST_SUITE_P(Values, ContactLawRestitution, ::testing::Values(0.3, 0.5, 0.9));

TEST(ContactLawHertz, DampingCalibrationInvertsRestitution) {
  for (const double e : {0.2, 0.95}) {
    const double zeta = contact::hertz_damping_ratio(e);
    EXPECT_NEAR(contact::hertz_restitution(zeta), e, 1e-9);
  }
  EXPECT_EQ(contact::hertz_damping_ratio(1.0), 0.0);
  // The README's value for e = 0.5, and the linear-spring formula differs.
  EXPECT_NEAR(contact::hertz_damping_ratio(0.5), 0.233, 1e-3);
  EXPECT_NEAR(contact::linear_damping_ratio(0.5), 0.2155, 1e-4);
}

TEST(ContactLawHertz, ElasticForceIsEnergyDerivative) {
  const contact::HertzNormal law{1.7, 0.0};
  for (const double dij : {0.8, 1.0, 1.25})
    for (const double dn : {1e-4, 3e-3, 2e-2}) {
      auto U = [&](double x) { return law.elastic_energy(contact::contact_radius(dij, x), x); };
      auto F = [&](double x) { return law.elastic_force(contact::contact_radius(dij, x), x); };
      const double h = 1e-4 * dn;
      const double a = contact::contact_radius(dij, dn);
      // dn = R - |r|: the force on j along n is +dU/d(dn) = -dU/d|r|.
      EXPECT_NEAR((U(dn + h) - U(dn - h)) / (2 * h) / F(dn), 1.0, 1e-7);
      EXPECT_NEAR((F(dn + h) - F(dn - h)) / (2 * h) / law.stiffness(a), 1.0, 1e-7);
      EXPECT_NEAR(F(dn), 1.7 * std::sqrt(dij) * std::pow(dn, 1.5), 1e-14 * F(dn));
    }
}

TEST(ContactLawHertz, PassForceIsMinusGradientOfPassEnergy) {
  // Force on j from the contact pass equals -grad_{x_j} of the elastic energy
  // the pass reports (no history: zero velocities, dt = 0).
  const ContactModel model = contact_model_from({.youngs_modulus = 1.3}, 0.0);
  const Vec3 xi(3.0, 3.1, 2.9);
  const Vec3 xj = xi + 0.97 * Vec3(0.3, -0.8, 0.52).normalized();
  auto energy = [&](const Vec3& x, Vec3* force_on_j) {
    Particles p;
    add_grain(p, xi, 0.9);
    add_grain(p, x, 1.1);
    LeesEdwardsCell cell(Vec3(6.0, 6.0, 6.0), 0.0);
    ContactTable table = test::table_of({{0, 1}});
    ContactSums sums;
    compute_contact_forces(p, cell, table, model, 0.0, sums);
    if (force_on_j) *force_on_j = p.force[1];
    return sums.elastic_energy;
  };
  Vec3 f;
  energy(xj, &f);
  ASSERT_GT(f.norm(), 0.0);
  EXPECT_GT(f.dot(xj - xi), 0.0);  // repulsive
  const double h = 1e-7;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = Vec3::Unit(k);
    const double grad = (energy(xj + h * e, nullptr) - energy(xj - h * e, nullptr)) / (2 * h);
    EXPECT_NEAR(-grad, f[k], 1e-6 * f.norm()) << "component " << k;
  }
}

// --------------------------------------------------------- tangential spring

// Two equal grains (d = 1) at a fixed overlap along x; j is driven by a
// prescribed velocity (positions frozen, so n and dn stay constant) and the
// contact pass alone advances the history.
struct FixedPair {
  Particles p;
  LeesEdwardsCell cell{Vec3::Constant(10.0), 0.0};
  ContactTable table = test::table_of({{0, 1}});
  ContactModel model;
  double overlap = 0.01;
  FixedPair(const ContactModel& m, const Vec3& n = Vec3::UnitX()) : model(m) {
    add_grain(p, Vec3::Constant(5.0), 1.0);
    add_grain(p, Vec3::Constant(5.0) + (1.0 - overlap) * n, 1.0);
  }
  double a() const { return contact::contact_radius(1.0, overlap); }
  double fn() const { return model.normal.elastic_force(a(), overlap); }
  ContactSums step(double dt) {
    ContactSums sums;
    compute_contact_forces(p, cell, table, model, dt, sums);
    return sums;
  }
};

TEST(ContactLawTangential, StickThenCoulombSlipAndReversal) {
  FixedPair pair(contact_model_from({.friction = 0.4}, 0.0));
  const Vec3 n = Vec3::UnitX();
  const Vec3 slip = Vec3(0.0, 0.6, 0.8);  // tangent direction of j's motion
  const double kt = pair.a(), limit = 0.4 * pair.fn();
  const double stick = limit / kt;  // displacement at the Coulomb limit
  const double delta = 1e-3 * stick, u = 1e-3, dt = delta / u;
  pair.p.velocity[1] = u * slip;
  double dissipated = 0, dissipated_first_stick = 0;
  const long n_forward = 3000;
  for (long k = 1; k <= n_forward; ++k) {
    const ContactSums s = pair.step(dt);
    dissipated += s.dissipated;
    if (k * delta < 0.999 * stick) dissipated_first_stick = dissipated;
    const Vec3 ft = pair.p.force[1] - pair.p.force[1].dot(n) * n;
    const double expect = std::min(kt * k * delta, limit);
    ASSERT_NEAR(ft.norm(), expect, 1e-9 * limit) << "step " << k;
    ASSERT_NEAR(ft.normalized().dot(-slip), 1.0, 1e-12);  // opposes the slip of j
    ASSERT_NEAR(pair.p.force[1].dot(n), pair.fn(), 1e-14);
    ASSERT_TRUE((pair.p.force[0] + pair.p.force[1]).isZero(1e-18));
  }
  // No dissipation while sticking, up to the time discretisation: the
  // per-step energy balance (stored before + work of the end-of-step force -
  // stored after) leaves kt delta^2 / 2 per step, i.e. a fraction delta/stick
  // = 1e-3 of the stored energy kt stick^2 / 2 over the stick phase.
  const double stick_energy = 0.5 * kt * stick * stick;
  EXPECT_GE(dissipated_first_stick, -1e-12 * stick_energy);
  EXPECT_LT(dissipated_first_stick, 2e-3 * stick_energy);
  // Dissipation = mu Fn times the slip beyond the stick distance (+ O(delta)).
  const double slid = n_forward * delta - stick;
  EXPECT_NEAR(dissipated / (limit * slid), 1.0, 2e-3);

  // Reverse: elastic unloading over 2 * stick (force passes zero), no
  // dissipation, then sliding the other way.
  pair.p.velocity[1] = -u * slip;
  double dissipated_back = 0;
  for (long k = 1; k <= 3000; ++k) {
    const ContactSums s = pair.step(dt);
    dissipated_back += s.dissipated;
    const double ft = (pair.p.force[1] - pair.p.force[1].dot(n) * n).dot(slip);  // signed along slip
    const double expect = std::min(-limit + kt * k * delta, limit);              // was -limit: opposing +slip
    ASSERT_NEAR(ft, expect, 1e-9 * limit) << "reverse step " << k;
    if (k * delta < 1.999 * stick) {
      ASSERT_LT(std::abs(dissipated_back), 4e-3 * stick_energy) << "elastic unloading dissipates, step " << k;
    }
  }
  EXPECT_NEAR(dissipated_back / (limit * (3000 * delta - 2 * stick)), 1.0, 2e-3);
}

TEST(ContactLawTangential, TorquesOfTangentialForce) {
  FixedPair pair(contact_model_from({.friction = 0.4, .rolling = false, .twisting = false}, 0.0));
  pair.p.velocity[1] = Vec3(0, 1e-3, 0);
  pair.step(1.0);
  const Vec3 n = Vec3::UnitX();
  const Vec3 ft = pair.p.force[1] - pair.p.force[1].dot(n) * n;
  ASSERT_GT(ft.norm(), 0.0);
  const double lever = 0.5 - 0.5 * pair.overlap;  // contact point halfway in the overlap
  // i feels -Ft at x_i + l n, j feels Ft at x_j - l n.
  EXPECT_TRUE(pair.p.torque[0].isApprox((lever * n).cross(-ft), 1e-12));
  EXPECT_TRUE(pair.p.torque[1].isApprox((-lever * n).cross(ft), 1e-12));
}

TEST(ContactLawTangential, RotateIntoPlaneKeepsLength) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  for (int t = 0; t < 100; ++t) {
    const Vec3 n = Vec3(g(rng), g(rng), g(rng)).normalized();
    Vec3 v(g(rng), g(rng), g(rng));
    const Vec3 before = v;
    contact::rotate_into_plane(v, n);
    EXPECT_NEAR(v.dot(n), 0.0, 1e-14 * before.norm());
    EXPECT_NEAR(v.norm(), before.norm(), 1e-14 * before.norm());
    const Vec3 projected = before - before.dot(n) * n;
    EXPECT_NEAR(v.normalized().dot(projected.normalized()), 1.0, 1e-14);
  }
  Vec3 zero = Vec3::Zero();
  contact::rotate_into_plane(zero, Vec3(Vec3::UnitX()));
  EXPECT_TRUE(zero.isZero(0.0));
}

TEST(ContactLawTangential, SpringFollowsRotatedContactPlane) {
  // Load the spring in stick along y, then move j around i at constant
  // overlap (velocities zero): the spring keeps its magnitude, lies in the new
  // tangent plane, along the projection of its old direction.
  FixedPair pair(contact_model_from({.friction = 0.4}, 0.0));
  const double kt = pair.a();
  pair.p.velocity[1] = Vec3(0, 1e-3, 0);
  for (int k = 0; k < 10; ++k) pair.step(0.1);  // 1e-3 of displacement, below stick 4e-3
  const double stored = 1e-3 * kt;
  pair.p.velocity[1].setZero();
  for (const double theta : {0.1, 0.4, -0.3}) {
    const Vec3 n(std::cos(theta), std::sin(theta), 0.0);
    pair.p.position[1] = pair.p.position[0] + (1.0 - pair.overlap) * n;
    pair.step(0.1);
    const Vec3 f = pair.p.force[1];
    const Vec3 ft = f - f.dot(n) * n;
    EXPECT_NEAR(ft.norm(), stored, 1e-12 * stored) << theta;
    EXPECT_NEAR(f.dot(n), pair.fn(), 1e-14) << theta;
    EXPECT_NEAR(ft.normalized().dot(-Vec3(-std::sin(theta), std::cos(theta), 0.0)), 1.0, 1e-12) << theta;
  }
}

// ----------------------------------------------------------- rolling / twist

TEST(ContactLawRolling, RollingTorqueGrowsThenSaturates) {
  FixedPair pair(contact_model_from({.friction = 0.4, .rolling = true, .twisting = true, .rolling_limit = 0.7}, 0.0));
  const double a = pair.a(), fn = pair.fn();
  const double k = 1.0 * a * a * a / 8.0;  // E a^3 / 8
  const double limit = 0.7 * a * fn;
  // Equal grains rolling on each other without slip: w_i = -w_j, so
  // l_i w_i + l_j w_j = 0 (no tangential slip), relative rotation 2 w.
  const double w = 1e-3;
  const Vec3 axis = Vec3(0.0, 0.6, -0.8);
  pair.p.angular_velocity[0] = -w * axis;
  pair.p.angular_velocity[1] = w * axis;
  const double angle_limit = limit / k;
  const double dt = 1e-3 * angle_limit / (2 * w);
  double dissipated = 0;
  for (long s = 1; s <= 3000; ++s) {
    dissipated += pair.step(dt).dissipated;
    const double expect = std::min(k * 2 * w * dt * s, limit);
    ASSERT_TRUE(pair.p.torque[1].isApprox(-expect * axis, 1e-9)) << s << ": " << pair.p.torque[1].transpose();
    ASSERT_TRUE((pair.p.torque[0] + pair.p.torque[1]).isZero(1e-18));
    const Vec3 n = Vec3::UnitX();
    ASSERT_LT((pair.p.force[1] - pair.p.force[1].dot(n) * n).norm(), 1e-15 * fn);
  }
  EXPECT_NEAR(dissipated / (limit * (3000 * 2 * w * dt - angle_limit)), 1.0, 2e-3);
}

TEST(ContactLawRolling, TwistTorqueGrowsThenSaturates) {
  const double mu = 0.3, tl = 8.0 / 15.0;
  FixedPair pair(contact_model_from({.friction = mu, .rolling = true, .twisting = true, .twisting_limit = tl}, 0.0));
  const double a = pair.a(), fn = pair.fn();
  const double k = a * a * a / 8.0;
  const double limit = tl * mu * a * fn;
  const double w = 2e-3;
  pair.p.angular_velocity[1] = w * Vec3::UnitX();  // spin about n
  const double dt = 1e-3 * limit / (k * w);
  for (long s = 1; s <= 3000; ++s) {
    pair.step(dt);
    const double expect = std::min(k * w * dt * s, limit);
    ASSERT_TRUE(pair.p.torque[1].isApprox(-expect * Vec3::UnitX(), 1e-9)) << s;
    ASSERT_TRUE((pair.p.torque[0] + pair.p.torque[1]).isZero(1e-18));
  }
}

TEST(ContactLawRolling, SwitchedOffGivesNoTorque) {
  for (const bool rolling : {false, true})
    for (const bool twisting : {false, true}) {
      FixedPair pair(contact_model_from({.rolling = rolling, .twisting = twisting}, 0.0));
      const Vec3 axis = Vec3::UnitZ();
      pair.p.angular_velocity[0] = -1e-3 * axis;  // pure rolling
      pair.p.angular_velocity[1] = 1e-3 * axis;
      for (int s = 0; s < 10; ++s) pair.step(1.0);
      EXPECT_EQ(pair.p.torque[1].dot(axis) != 0.0, rolling) << rolling << twisting;
      pair.p.angular_velocity[0].setZero();  // pure twist
      pair.p.angular_velocity[1] = 1e-3 * Vec3::UnitX();
      pair.table.reset_history(0);
      for (int s = 0; s < 10; ++s) pair.step(1.0);
      EXPECT_EQ(pair.p.torque[1].x() != 0.0, twisting) << rolling << twisting;
    }
}

// ------------------------------------------------- Newton's third law, L

TEST(ContactLawBalance, ForcesAndTorquesBalanceInRandomCluster) {
  // A jittered, compressed 3x3x3 cluster with random velocities and spins,
  // integrated for a while so springs load, slide, roll and twist. At every
  // step: sum F = 0 and sum (x x F + torque) = 0 about the origin.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Particles p;
  const double L = 40.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        const Vec3 x = Vec3::Constant(0.5 * L) + 0.96 * Vec3(i, j, k) + 0.02 * Vec3(u(rng), u(rng), u(rng));
        add_grain(p, x, 1.0 + 0.1 * u(rng));
        p.velocity.back() = 0.02 * Vec3(u(rng), u(rng), u(rng));
        p.angular_velocity.back() = 0.05 * Vec3(u(rng), u(rng), u(rng));
      }
  LeesEdwardsCell cell(Vec3::Constant(L), 0.0);
  NeighborList list;
  ContactTable table;
  test::build_table(p, cell, list, table);
  const ContactModel model = contact_model_from(
      {.friction = 0.3, .rolling_limit = 0.2, .twisting_limit = 8.0 / 15.0, .tangential_damping = 0.1}, 0.2);
  const double dt = 0.02;
  int sliding = 0, contacts = 0;
  compute_contact_forces(p, cell, table, model, dt);
  for (int step = 0; step < 200; ++step) {
    half_kick(p, dt);
    drift(p, cell, dt);
    int slide_now = 0;
    const auto totals = compute_contact_forces(p, cell, table, model, dt, [&](const ContactRecord& c) {
      if (c.normal_force.norm() > 0 && c.tangential_force.norm() >= (1 - 1e-12) * 0.3 * c.normal_force.norm())
        ++slide_now;
    });
    half_kick(p, dt);
    sliding += slide_now;
    contacts += totals.contacts;
    Vec3 f = Vec3::Zero(), moment = Vec3::Zero();
    double scale = 0;
    for (std::size_t g = 0; g < p.size(); ++g) {
      f += p.force[g];
      moment += p.position[g].cross(p.force[g]) + p.torque[g];
      scale += p.force[g].norm();
    }
    if (scale == 0.0) continue;  // only force-free (clamped) contacts left
    ASSERT_LT(f.norm(), 1e-13 * scale) << "step " << step;
    ASSERT_LT(moment.norm(), 1e-13 * scale * L) << "step " << step;
  }
  EXPECT_GT(contacts, 200 * 20);
  EXPECT_GT(sliding, 100);  // the Coulomb branch was exercised
}

}  // namespace
}  // namespace granheat
