// Blow-up detection of Simulation::step_and_measure (issue: a numerical
// blow-up stops the run with a message naming the step, the grain and the
// likely cause): a non-finite grain, an overlap far beyond the Hertz scale,
// and mechanical energy created without work. A sane sheared run passes the
// same checks at every measured step.
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "granheat/core/error.hpp"
#include "thermal_support.hpp"

namespace granheat {
namespace {

using thermal_test::jammed_packing;
using thermal_test::Packing;

Simulation shearing() {
  const Packing& p = jammed_packing();
  Simulation sim(p.config, p.particles, p.cell);
  sim.start_shear();
  return sim;
}

std::string error_of(Simulation& sim) {
  try {
    sim.step_and_measure();
  } catch (const NumericalError& e) {
    return e.what();
  }
  return "";
}

void expect_contains(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
}

TEST(BlowUp, SaneShearPassesEveryCheck) {
  Simulation sim = shearing();
  for (int row = 0; row < 20; ++row) {
    for (int k = 0; k < 49; ++k) sim.step();
    ASSERT_NO_THROW(sim.step_and_measure()) << "row " << row;
  }
}

TEST(BlowUp, NonFiniteGrainIsNamedWithTheStep) {
  Simulation sim = shearing();
  sim.step_and_measure();
  sim.particles().velocity[17].y() = std::numeric_limits<Real>::quiet_NaN();
  const std::string e = error_of(sim);
  expect_contains(e, "non-finite state at step " + std::to_string(sim.steps()));
  expect_contains(e, "grain 17 has position");
  expect_contains(e, "numerics.time_step_fraction");
}

TEST(BlowUp, DeepOverlapNamesBothGrains) {
  Simulation sim = shearing();
  sim.step_and_measure();
  // Grain 5 put almost onto the centre of grain 40 (with its velocity, so
  // the pair does not separate before the check).
  Particles& p = sim.particles();
  p.position[5] = p.position[40] + Vec3(0.3 * p.diameter[40], 0.0, 0.0);
  p.velocity[5] = p.velocity[40];
  const std::string e = error_of(sim);
  expect_contains(e, "between grains 5 and 40");
  expect_contains(e, "pair diameters");
  expect_contains(e, "cell.mass_factor");
}

TEST(BlowUp, EnergyCreatedWithoutWorkIsCaught) {
  Simulation sim = shearing();
  sim.step_and_measure();  // the budget's baseline
  sim.step_and_measure();  // still fine
  // Every peculiar velocity multiplied by 30 out of nowhere: kinetic energy x 900.
  Particles& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Real stream = sim.cell().streaming_velocity(p.position[i].y());
    p.velocity[i].x() = stream + 30.0 * (p.velocity[i].x() - stream);
    p.velocity[i].y() *= 30.0;
    p.velocity[i].z() *= 30.0;
  }
  const std::string e = error_of(sim);
  expect_contains(e, "the mechanical energy grew by");
  expect_contains(e, "without work at step " + std::to_string(sim.steps()));
}

// The thermal fields are checked too (issue 30: a NaN temperature ran to the
// end with status complete).
Simulation shearing_with_heat(double time_scale = 1.0) {
  const Packing& p = jammed_packing();
  Config config = p.config;
  config.thermal.enabled = true;
  config.thermal.gradient = {0.0, 1.0, 0.0};
  config.thermal.time_scale = time_scale;
  Simulation sim(config, p.particles, p.cell);
  sim.start_shear();
  return sim;
}

TEST(BlowUp, NonFiniteTemperatureIsNamedWithTheStep) {
  Simulation sim = shearing_with_heat();
  ASSERT_NO_THROW(sim.step_and_measure());
  sim.thermal().theta[0] = std::numeric_limits<Real>::quiet_NaN();
  const std::string e = error_of(sim);
  expect_contains(e, "non-finite temperature at step " + std::to_string(sim.steps()));
  expect_contains(e, "grain 0 has theta nan");
  expect_contains(e, "thermal.time_scale");
}

TEST(BlowUp, NonFiniteHeatCapacityIsCaught) {
  Simulation sim = shearing_with_heat();
  ASSERT_NO_THROW(sim.step_and_measure());
  sim.thermal().capacity[3] = std::numeric_limits<Real>::infinity();
  expect_contains(error_of(sim), "heat capacity inf");
}

// A capacity far below the conductances (a config that bypassed the check,
// or a network far denser than the check's estimate) asks for more
// sub-steps than a step may take: an error naming the keys, not an
// overflowing count (one sub-step of NaN) or a step that takes years.
TEST(BlowUp, ExplicitSubStepsBeyondTheLimitAreAnError) {
  for (const double time_scale : {1e-20, 1e-300}) {
    SCOPED_TRACE(time_scale);
    Simulation sim = shearing_with_heat(time_scale);
    try {
      sim.step();
      ADD_FAILURE() << "no error";
    } catch (const NumericalError& e) {
      expect_contains(e.what(), "sub-steps at the stability bound");
      expect_contains(e.what(), "more than 1e+06");
      expect_contains(e.what(), "thermal.time_scale");
    }
  }
}

}  // namespace
}  // namespace granheat
