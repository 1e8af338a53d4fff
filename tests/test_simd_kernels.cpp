// The contact-law kernels of every instruction set this CPU runs
// (forces/contact_laws.hpp) against the generic one: the same bits for
// forces, torques, history, conductances and the pass totals, on a sheared,
// moving packing with rolling, twist and conduction; and the selection by
// name, with its errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "granheat/core/error.hpp"
#include "granheat/forces/contact_laws.hpp"
#include "granheat/forces/threaded_contact_pass.hpp"
#include "thermal_support.hpp"

namespace granheat {
namespace {

using thermal_test::Packing;
using thermal_test::sheared_packing;

// Restores the kernel in use when a test ends.
struct KernelGuard {
  std::string saved = simd_kernel();
  ~KernelGuard() { select_simd_kernel(saved); }
};

struct PassResult {
  Particles particles;
  ContactTable table;
  ContactPassTotals totals;
  std::vector<Real> conductance, dissipated, elastic;
};

// The sheared test packing with `keys` set, sheared for `steps` steps (the
// contacts then have history, some slide).
Simulation sheared_for(const std::vector<std::string>& keys, int steps) {
  const Packing& pk = sheared_packing();
  Simulation sim(parse_config("", keys, "<simd test>"), pk.particles, pk.cell);
  sim.start_shear();
  for (int s = 0; s < steps; ++s) sim.step();
  return sim;
}

PassResult pass_with(const std::string& kernel, Simulation& sim) {
  select_simd_kernel(kernel);
  PassResult r{sim.particles(), sim.contacts(), {}, {}, {}, {}};
  auto record = [&](const ContactRecord& c) {
    r.conductance.push_back(c.conductance);
    r.dissipated.push_back(c.dissipated);
    r.elastic.push_back(c.elastic_energy);
  };
  r.totals = compute_contact_forces(r.particles, sim.cell(), r.table, sim.model(), sim.time_step(), record);
  return r;
}

void expect_same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(a[i][k], b[i][k]) << what << " of " << i << ", axis " << k;
}

TEST(SimdKernels, GenericIsAlwaysAvailableAndFirst) {
  const std::vector<std::string> names = available_simd_kernels();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "generic");
  // The kernel in use is one of them (the widest, unless GRANHEAT_SIMD says otherwise).
  EXPECT_NE(std::find(names.begin(), names.end(), simd_kernel()), names.end());
}

TEST(SimdKernels, EveryKernelGivesTheGenericBits) {
  KernelGuard guard;
  Simulation sim = sheared_for({"grains.count=300", "grains.seed=7", "thermal.enabled=true", "material.rolling=true",
                                "material.twisting=true", "material.tangential_damping=0.2"},
                               30);
  const PassResult ref = pass_with("generic", sim);
  ASSERT_GT(ref.totals.contacts, 300);
  for (const std::string& name : available_simd_kernels()) {
    SCOPED_TRACE(name);
    const PassResult r = pass_with(name, sim);
    expect_same_bits(r.particles.force, ref.particles.force, "force");
    expect_same_bits(r.particles.torque, ref.particles.torque, "torque");
    expect_same_bits(r.table.tangential_displacement, ref.table.tangential_displacement, "tangential spring");
    expect_same_bits(r.table.rolling_angle, ref.table.rolling_angle, "rolling angle");
    EXPECT_EQ(r.table.twist_angle, ref.table.twist_angle);
    EXPECT_EQ(r.table.contact_radius, ref.table.contact_radius);
    EXPECT_EQ(r.conductance, ref.conductance);
    EXPECT_EQ(r.dissipated, ref.dissipated);
    EXPECT_EQ(r.elastic, ref.elastic);
    EXPECT_EQ(r.totals.virial_yy, ref.totals.virial_yy);
    EXPECT_EQ(r.totals.virial_xy, ref.totals.virial_xy);
    EXPECT_EQ(r.totals.virial_trace, ref.totals.virial_trace);
    EXPECT_EQ(r.totals.dissipated, ref.totals.dissipated);
    EXPECT_EQ(r.totals.contacts, ref.totals.contacts);
  }
}

// The fused conduction (stage 3b, ConductionKernel, then stage 4): every
// kernel gives the generic kernel's HeatSums bit for bit, for 1 to 3
// fields, with one conductivity and with per-grain ones; on 2 threads, so
// that the reduction of the threads' sums runs too.
TEST(SimdKernels, FusedConductionGivesTheGenericBits) {
  KernelGuard guard;
  Simulation sim = sheared_for({"thermal.enabled=true", "thermal.measure_tensor=true"}, 30);  // theta has moved on
  const ThermalState& th = sim.thermal();
  ASSERT_EQ(th.fields(), 3U);
  Particles mixed = sim.particles();
  for (std::size_t i = 0; i < mixed.size(); i += 3) mixed.conductivity[i] *= 2.5;  // a third of the grains
  for (const bool uniform : {true, false}) {
    for (const std::size_t fields : {1U, 2U, 3U}) {
      SCOPED_TRACE(std::string(uniform ? "one ks, " : "per-grain ks, ") + std::to_string(fields) + " fields");
      auto sums_with = [&](const std::string& kernel) {
        select_simd_kernel(kernel);
        Particles p = uniform ? sim.particles() : mixed;
        ContactTable table = sim.contacts();
        ThreadedContactPass pass;
        ThreadedPassRequest request;
        request.threads = 2;
        request.conduction = {th.theta.data(), th.gradient.data(), fields, th.grains};
        std::vector<Real> heat_sums;
        request.heat_sums = &heat_sums;
        pass.run(p, sim.cell(), table, sim.model(), sim.time_step(), request);
        return heat_sums;
      };
      const std::vector<Real> ref = sums_with("generic");
      ASSERT_EQ(ref.size(), heat_sums_stride(fields) * th.grains);
      // Not all zero: the flows and the conductance sums are there.
      std::size_t flows = 0, sums = 0;
      for (std::size_t k = 0; k < ref.size(); ++k)
        (k % heat_sums_stride(fields) == fields ? sums : flows) += ref[k] != 0.0 ? 1 : 0;
      ASSERT_GT(flows, th.grains / 2);
      ASSERT_GT(sums, th.grains / 2);
      for (const std::string& name : available_simd_kernels()) {
        SCOPED_TRACE(name);
        EXPECT_EQ(sums_with(name), ref);
      }
    }
  }
}

// The one-pair table of slot c of t.
ContactTable single_pair(const ContactTable& t, std::size_t c) {
  ContactTable one;
  one.first = {t.first[c]};
  one.second = {t.second[c]};
  one.tangential_displacement = {t.tangential_displacement[c]};
  one.rolling_angle = {t.rolling_angle[c]};
  one.twist_angle = {t.twist_angle[c]};
  one.contact_radius = {t.contact_radius[c]};
  return one;
}

// Stage 1 packs the touching pairs of each block to the front (a SIMD
// left-pack with AVX2) and the laws run on whole vectors: each listed pair
// must still get exactly the law it gets when it is alone in the table,
// whatever its place in a block and whether the pairs around it touch.
// Three chunks (ThreadedContactPass), so that blocks end at places that are
// not multiples of the vector width; the pairs that do not touch are given
// a history, as if they had just separated, which the pass must reset.
TEST(SimdKernels, EveryListedPairGetsTheLawItGetsAlone) {
  KernelGuard guard;
  Simulation sim = sheared_for({"material.rolling=true", "material.twisting=true"}, 20);
  ContactTable listed = sim.contacts();
  const Particles& grains = sim.particles();
  std::size_t separated = 0;
  for (std::size_t q = 0; q < listed.size(); ++q) {
    const auto i = static_cast<std::size_t>(listed.first[q]), j = static_cast<std::size_t>(listed.second[q]);
    const Vec3 r = sim.cell().nearest_image(grains.position[i], grains.position[j]).branch;
    if (r.norm() < 0.5 * (grains.diameter[i] + grains.diameter[j])) continue;
    listed.tangential_displacement[q] = Vec3(1e-3, -2e-3, 5e-4) * grains.diameter[i];
    listed.rolling_angle[q] = Vec3(0.1, 0.2, -0.3);
    listed.twist_angle[q] = 0.05;
    listed.contact_radius[q] = 0.01 * grains.diameter[i];
    ++separated;
  }
  ASSERT_GT(separated, 20u);
  ASSERT_GT(listed.size(), 3 * detail::kContactBlock);  // several blocks per chunk

  for (const std::string& name : available_simd_kernels()) {
    SCOPED_TRACE(name);
    select_simd_kernel(name);
    Particles all = grains;
    ContactTable table = listed;
    ThreadedContactPass pass;
    ThreadedPassRequest request;
    request.threads = 3;
    const ContactPassTotals totals = pass.run(all, sim.cell(), table, sim.model(), sim.time_step(), request);
    Index touching = 0;
    std::vector<Vec3> force(grains.size(), Vec3::Zero()), torque(grains.size(), Vec3::Zero());
    for (std::size_t q = 0; q < listed.size(); ++q) {
      Particles alone = grains;
      ContactTable one = single_pair(listed, q);
      touching += compute_contact_forces(alone, sim.cell(), one, sim.model(), sim.time_step()).contacts;
      ASSERT_EQ(table.tangential_displacement[q], one.tangential_displacement[0]) << "pair " << q;
      ASSERT_EQ(table.rolling_angle[q], one.rolling_angle[0]) << "pair " << q;
      ASSERT_EQ(table.twist_angle[q], one.twist_angle[0]) << "pair " << q;
      ASSERT_EQ(table.contact_radius[q], one.contact_radius[0]) << "pair " << q;
      for (const std::size_t g : {static_cast<std::size_t>(one.first[0]), static_cast<std::size_t>(one.second[0])}) {
        force[g] += alone.force[g];
        torque[g] += alone.torque[g];
      }
    }
    EXPECT_EQ(totals.contacts, touching);
    EXPECT_EQ(static_cast<std::size_t>(touching) + separated, listed.size());
    for (std::size_t g = 0; g < grains.size(); ++g) {
      // The same terms; the pass adds them in another order (per chunk).
      EXPECT_LE((all.force[g] - force[g]).norm(), 1e-10 * (force[g].norm() + 1e-30)) << "grain " << g;
      EXPECT_LE((all.torque[g] - torque[g]).norm(), 1e-10 * (torque[g].norm() + 1e-30)) << "grain " << g;
    }
  }
}

TEST(SimdKernels, SelectionByNameAndItsErrors) {
  KernelGuard guard;
  select_simd_kernel("generic");
  EXPECT_EQ(simd_kernel(), "generic");
  try {
    select_simd_kernel("sse9");
    FAIL() << "an unknown kernel was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown SIMD kernel 'sse9'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("generic"), std::string::npos) << e.what();
  }
  EXPECT_EQ(simd_kernel(), "generic");  // unchanged by the refused choice
}

}  // namespace
}  // namespace granheat
