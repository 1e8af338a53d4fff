// Simulation (app/simulation.hpp) end to end on small samples: the time step
// and the contact time it derives from, a short sheared run at constant
// sigma_yy (peculiar momentum balance, the Ly control), and reproducibility.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "granheat/app/simulation.hpp"
#include "granheat/integrate/velocity_verlet.hpp"
#include "granheat/scenario/config.hpp"
#include "test_support.hpp"

namespace granheat {
namespace {

Config small_config(std::vector<std::string> overrides) {
  // Short preparation; the thermal model off; output to nowhere (nothing is
  // written by Simulation itself).
  std::vector<std::string> base = {"grains.count=250", "preparation.relax_time=50", "thermal.enabled=false"};
  base.insert(base.end(), overrides.begin(), overrides.end());
  return parse_config("", base);
}

TEST(Simulation, TimeStepIsFractionOfContactTime) {
  for (const auto& [fraction, kappa, E] : {std::tuple{0.05, 1e-3, 1.0}, std::tuple{0.03, 1e-4, 2.0e7}}) {
    const Config c = parse_config(
        "", {"numerics.time_step_fraction=" + std::to_string(fraction), "loading.kappa=" + std::to_string(kappa),
             "material.youngs_modulus=" + std::to_string(E), "grains.count=120"});
    const DerivedParameters d = derive_parameters(c);
    EXPECT_DOUBLE_EQ(d.time_step, fraction * d.contact_time);
    // The contact time from the Hertz law itself: the typical force
    // F* = sigma_yy d^2 sets the overlap (Fn = E d^1/2 dn^3/2) and the
    // stiffness kn = 1.5 E a; t_c = pi sqrt(m_ij / kn) with m_ij = m / 2.
    const double dm = c.grains.diameter, sigma = kappa * E;
    const double dn = std::pow(sigma * dm * dm / (E * std::sqrt(dm)), 2.0 / 3.0);
    const contact::HertzNormal law{E, 0.0};
    const double a = contact::contact_radius(dm, dn);
    EXPECT_NEAR(law.elastic_force(a, dn) / (sigma * dm * dm), 1.0, 1e-12);
    EXPECT_NEAR(d.contact_time / (std::numbers::pi * std::sqrt(0.5 * d.grain_mass / law.stiffness(a))), 1.0, 1e-12);
    EXPECT_DOUBLE_EQ(d.normal_stress, sigma);
    Simulation sim(c);
    EXPECT_DOUBLE_EQ(sim.time_step(), d.time_step);
  }
}

TEST(Simulation, ContactTimeIsHalfPeriodOfLoadedPair) {
  // Physical meaning of derived.contact_time: two equal grains pressed
  // together by the typical force F* = sigma_yy d^2 oscillate about the
  // equilibrium overlap with half period pi sqrt(m_ij / kn*) (small
  // amplitude), integrated here with the code's own contact pass + Verlet.
  const Config c = parse_config("", {"material.restitution=1.0", "loading.kappa=1e-3"});
  const DerivedParameters d = derive_parameters(c);
  const ContactModel model = contact_model_from(c.material, d.damping_ratio);
  const Real force = d.normal_stress;  // d = 1
  Particles p;
  const Vec3 n = Vec3(0.2, 1.0, -0.4).normalized();
  const Real dn = std::pow(force, 2.0 / 3.0);  // E = d = 1
  test::add_grain(p, Vec3::Constant(5.0), 1.0, c.material.density);
  test::add_grain(p, Vec3::Constant(5.0) + (1.0 - dn) * n, 1.0, c.material.density);
  p.velocity[1] = 1e-4 * std::sqrt(force) * n;  // small perturbation
  LeesEdwardsCell cell(Vec3::Constant(10.0), 0.0);
  ContactTable table = test::table_of({{0, 1}});
  const Real dt = d.contact_time / 2000.0;
  auto forces = [&] {
    compute_contact_forces(p, cell, table, model, dt);
    p.force[1] -= force * n;  // external load pressing the grains together
    p.force[0] += force * n;
  };
  forces();
  std::vector<Real> crossings;
  Real prev = dn - (1.0 - (p.position[1] - p.position[0]).norm());
  for (int s = 0; s < 20000 && crossings.size() < 5; ++s) {
    half_kick(p, dt);
    drift(p, cell, dt);
    forces();
    half_kick(p, dt);
    const Real x = dn - (1.0 - (p.position[1] - p.position[0]).norm());
    if ((x > 0) != (prev > 0)) crossings.push_back((s + 1 - x / (x - prev)) * dt);
    prev = x;
  }
  ASSERT_EQ(crossings.size(), 5u);
  const Real half_period = (crossings[4] - crossings[0]) / 4.0;
  EXPECT_NEAR(half_period / d.contact_time, 1.0, 1e-4);
}

// One prepared and sheared run, shared by the tests below.
struct ShearedRun {
  Real target = 0, mean_sigma_yy = 0;
  Real max_momentum_x_residual = 0, max_momentum_yz = 0, momentum_scale = 0, max_predicted = 0;
  Real ly_start = 0, ly_end = 0;
  long shear_steps = 0;
  bool prepared_at_target = false;
};

Vec3 peculiar_momentum(const Simulation& sim) {
  const Particles& p = sim.particles();
  Vec3 m = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    Vec3 v = p.velocity[i];
    v.x() -= sim.cell().streaming_velocity(p.position[i].y());
    m += p.mass[i] * v;
  }
  return m;
}

const ShearedRun& sheared_run() {
  static const ShearedRun run = [] {
    ShearedRun r;
    Simulation sim(small_config({"loading.strain=2.0", "grains.seed=1"}));
    sim.prepare();
    r.target = sim.derived().normal_stress;
    r.prepared_at_target = std::abs(sim.last_sigma_yy() / r.target - 1.0) < 0.1;
    sim.start_shear();
    const Real rate = sim.cell().shear_rate();
    const Particles& p = sim.particles();
    r.shear_steps = static_cast<long>(2.0 / (rate * sim.time_step()));
    r.ly_start = sim.cell().lengths().y();
    // Peculiar momentum balance. Contact forces are pairwise, and a wrap
    // shifts v_x and the streaming velocity alike, so sum m v' changes only
    // through the streaming reference gamma_dot (y - Ly/2): by
    // -gamma_dot dt P_y in the drift, and in the affine dilation (which
    // scales y and Ly by f = Ly'/Ly and leaves the lab velocities alone) by
    // -(f - 1) gamma_dot sum m (y - Ly/2) with the positions at the start of
    // the step. Everything else is round-off.
    Vec3 predicted = peculiar_momentum(sim);
    Real sum_sigma = 0;
    for (long s = 0; s < r.shear_steps; ++s) {
      const Real ly_before = sim.cell().lengths().y();
      Real first_moment = 0, py = 0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        first_moment += p.mass[i] * (p.position[i].y() - 0.5 * ly_before);
        py += p.mass[i] * p.velocity[i].y();
      }
      sim.step();
      const Real f = sim.cell().lengths().y() / ly_before;
      predicted.x() -= (f - 1.0) * rate * first_moment + rate * sim.time_step() * py;
      sum_sigma += sim.last_sigma_yy();
      if (s % 20 == 0 || s + 1 == r.shear_steps) {
        const Vec3 pm = peculiar_momentum(sim);
        Real scale = 0;
        for (std::size_t i = 0; i < p.size(); ++i)
          scale += p.mass[i] * std::abs(p.velocity[i].x() - sim.cell().streaming_velocity(p.position[i].y()));
        r.momentum_scale = std::max(r.momentum_scale, scale);
        r.max_momentum_x_residual = std::max(r.max_momentum_x_residual, std::abs(pm.x() - predicted.x()));
        r.max_predicted = std::max(r.max_predicted, std::abs(predicted.x()));
        r.max_momentum_yz = std::max({r.max_momentum_yz, std::abs(pm.y()), std::abs(pm.z())});
      }
    }
    r.mean_sigma_yy = sum_sigma / static_cast<Real>(r.shear_steps);
    r.ly_end = sim.cell().lengths().y();
    return r;
  }();
  return run;
}

TEST(SimulationShear, PreparationReachesTarget) {
  const ShearedRun& r = sheared_run();
  EXPECT_TRUE(r.prepared_at_target);
  EXPECT_GT(r.shear_steps, 1000);
}

TEST(SimulationShear, PeculiarMomentumStaysZero) {
  const ShearedRun& r = sheared_run();
  ASSERT_GT(r.momentum_scale, 0.0);
  // y and z: conserved exactly (round-off).
  EXPECT_LT(r.max_momentum_yz, 1e-9 * r.momentum_scale);
  // x: equal to the documented dilation drift to round-off ...
  EXPECT_LT(r.max_momentum_x_residual, 1e-9 * r.momentum_scale);
  // ... which itself stays a small fraction of the momentum fluctuations
  // (grains moving independently would give about 1/sqrt(N) = 6%).
  EXPECT_LT(r.max_predicted, 0.01 * r.momentum_scale);
}

TEST(SimulationShear, LyControlHoldsMeanNormalStress) {
  const ShearedRun& r = sheared_run();
  // 250 grains, strain 2 including the dilatant start: the time average is
  // within a few percent (1-7% over seeds 1-6); 15% is the loose bound.
  EXPECT_NEAR(r.mean_sigma_yy / r.target, 1.0, 0.15);
  EXPECT_NE(r.ly_end, r.ly_start);  // the height did move
}

struct Trajectory {
  std::vector<Vec3> x, v, w;
  Vec3 lengths;
  Real offset = 0;
  long builds = 0;
};

Trajectory short_run(std::uint64_t seed) {
  Simulation sim(small_config({"grains.count=120", "preparation.relax_time=20", "preparation.compression_time=300",
                               "grains.seed=" + std::to_string(seed)}));
  sim.prepare();
  sim.start_shear();
  for (int s = 0; s < 400; ++s) sim.step();
  const Particles& p = sim.particles();
  return {p.position,
          p.velocity,
          p.angular_velocity,
          sim.cell().lengths(),
          sim.cell().shear_offset(),
          sim.neighbors().builds()};
}

TEST(SimulationShear, SameSeedIsBitwiseReproducible) {
  const Trajectory a = short_run(7), b = short_run(7);
  ASSERT_EQ(a.x.size(), b.x.size());
  for (std::size_t i = 0; i < a.x.size(); ++i) {
    ASSERT_EQ(a.x[i], b.x[i]) << i;
    ASSERT_EQ(a.v[i], b.v[i]) << i;
    ASSERT_EQ(a.w[i], b.w[i]) << i;
  }
  EXPECT_EQ(a.lengths, b.lengths);
  EXPECT_EQ(a.offset, b.offset);
  EXPECT_EQ(a.builds, b.builds);
  // A different seed: a different sample and trajectory.
  const Trajectory c = short_run(8);
  Real max_diff = 0;
  for (std::size_t i = 0; i < std::min(a.x.size(), c.x.size()); ++i)
    max_diff = std::max(max_diff, (a.x[i] - c.x[i]).norm());
  EXPECT_GT(max_diff, 0.5);
  EXPECT_NE(a.lengths, c.lengths);
}

}  // namespace
}  // namespace granheat
