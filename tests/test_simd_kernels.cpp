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
  const Packing& pk = sheared_packing();
  const Config c = parse_config("",
                                {"grains.count=300", "grains.seed=7", "thermal.enabled=true", "material.rolling=true",
                                 "material.twisting=true", "material.tangential_damping=0.2"},
                                "<simd test>");
  Simulation sim(c, pk.particles, pk.cell);
  sim.start_shear();
  for (int s = 0; s < 30; ++s) sim.step();  // contacts with history, some sliding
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
