// No heap allocation in the step loop: a time step reuses every buffer,
// and so do the neighbour-list rebuilds and the spatial sorts once the
// buffers have their size; with the thermal model on
// or off, the fused explicit conduction, the network path or CVODE (its
// matrix-free SPGMR, or KLU on the Jacobian it assembles into buffers it
// keeps), on one thread or several. The test binary counts every operator
// new (not the C library's malloc: KLU's own storage for a new sparsity
// pattern is not counted).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include "thermal_support.hpp"

// Under AddressSanitizer the allocation functions are the sanitizer's (it
// pairs every new with its own delete): the count is taken in the other
// builds only.
#if defined(__SANITIZE_ADDRESS__)
#define GRANHEAT_COUNT_ALLOCATIONS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GRANHEAT_COUNT_ALLOCATIONS 0
#endif
#endif
#ifndef GRANHEAT_COUNT_ALLOCATIONS
#define GRANHEAT_COUNT_ALLOCATIONS 1
#endif

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

#if GRANHEAT_COUNT_ALLOCATIONS
// Replacements of the global allocation functions for the whole test binary
// (plain and nothrow; the aligned ones are left to the library, whose
// aligned new and delete pair with each other): they count, then do what
// the default ones do.
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
// GCC 12 sees the free of a pointer that its inlined operator new got from
// malloc as a mismatch (-Wmismatched-new-delete); it is the pairing the
// replacement intends.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#endif

namespace granheat {
namespace {

struct StepCase {
  const char* name;
  std::vector<std::string> overrides;
};

class StepLoop : public ::testing::TestWithParam<StepCase> {};

TEST_P(StepLoop, AllocatesNothingBetweenRebuilds) {
  if (!GRANHEAT_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const thermal_test::Packing& pk = thermal_test::sheared_packing();
  // A wide skin: no rebuild in the window.
  std::vector<std::string> o = {"grains.count=300", "grains.seed=7", "material.rolling=true", "material.twisting=true",
                                "numerics.skin=1.5"};
  o.insert(o.end(), GetParam().overrides.begin(), GetParam().overrides.end());
  Simulation sim(parse_config("", o, "<allocation test>"), pk.particles, pk.cell);
  sim.start_shear();
  for (int k = 0; k < 20; ++k) sim.step();  // buffers sized, OpenMP team made
  const long builds = sim.neighbors().builds(), sorts = sim.last_sort_step();
  const long before = g_allocations.load();
  for (int k = 0; k < 50; ++k) sim.step();
  const long allocations = g_allocations.load() - before;
  ASSERT_EQ(sim.neighbors().builds(), builds) << "a rebuild in the window: the test would not test the step alone";
  ASSERT_EQ(sim.last_sort_step(), sorts);
  EXPECT_EQ(allocations, 0) << "operator new calls in 50 steps";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, StepLoop,
    ::testing::Values(
        StepCase{"mechanics", {}}, StepCase{"mechanics_2_threads", {"numerics.threads=2"}},
        StepCase{"fused_conduction", {"thermal.enabled=true", "thermal.gradient=[0, 1, 0]", "numerics.threads=2"}},
        StepCase{"tensor", {"thermal.enabled=true", "thermal.measure_tensor=true", "numerics.threads=2"}},
        StepCase{"shear_heating", {"thermal.enabled=true", "thermal.gradient=[0, 1, 0]", "heating.shear_heating=true"}},
        // the network recorded in the pass, integrated on it (explicit, sub-cycled)
        StepCase{"network_path",
                 {"thermal.enabled=true", "thermal.gradient=[0, 1, 0]", "thermal.substeps=3", "numerics.threads=2"}},
        StepCase{"cvode_gmres", {"thermal.enabled=true", "thermal.gradient=[0, 1, 0]", "thermal.integrator=\"cvode\""}},
        StepCase{"cvode_klu",
                 {"thermal.enabled=true", "thermal.gradient=[0, 1, 0]", "thermal.integrator=\"cvode\"",
                  "thermal.linear_solver=\"klu\""}}),
    [](const ::testing::TestParamInfo<StepCase>& info) { return std::string(info.param.name); });

// A spatial sort (numerics.sort_every, Simulation::sort_grains) permutes
// every grain array, the temperatures, the shear-heating deposits and the
// contact table in place, with scratch kept from the sorts before; the
// rebuild after it reuses the list's memory. Once two sorts have sized it
// all, steps with sorts and rebuilds allocate nothing.
TEST(SortingStepLoop, AllocatesNothingOnceTwoSortsHaveSizedTheScratch) {
  if (!GRANHEAT_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const thermal_test::Packing& pk = thermal_test::sheared_packing();
  Simulation sim(parse_config("",
                              {"grains.count=300", "grains.seed=7", "numerics.sort_every=10", "thermal.enabled=true",
                               "thermal.gradient=[0, 1, 0]", "heating.shear_heating=true"},
                              "<allocation test>"),
                 pk.particles, pk.cell);
  sim.start_shear();
  for (int k = 0; k < 25; ++k) sim.step();  // two sorts
  const long sorts = sim.last_sort_step(), builds = sim.neighbors().builds();
  const long before = g_allocations.load();
  for (int k = 0; k < 30; ++k) sim.step();
  const long allocations = g_allocations.load() - before;
  ASSERT_EQ(sim.last_sort_step(), sorts + 30) << "three sorts in the window";
  ASSERT_GE(sim.neighbors().builds(), builds + 3) << "a rebuild after each sort";
  EXPECT_EQ(allocations, 0) << "operator new calls in 30 steps with 3 sorts";
}

// A neighbour-list rebuild (the list, then the table's merge of history)
// reuses the memory of the ones before: fresh memory costs a page fault per
// 4 KB on first touch, which in a VM took more time than the merge itself.
// After two rebuilds, of different lists, a third allocates nothing.
TEST(Rebuild, ReusesTheMemoryOfTheRebuildsBefore) {
  if (!GRANHEAT_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const thermal_test::Packing& pk = thermal_test::sheared_packing();
  LeesEdwardsCell cell = pk.cell;
  const Real offset = cell.shear_offset();
  NeighborList list(pk.particles.max_diameter(), 0.3);
  ContactTable table;
  list.build(pk.particles, cell);
  table.assign_pairs(list.first(), list.second());
  const std::size_t first_size = table.size();
  cell.set_shear_offset(std::fmod(offset + 0.37 * cell.lengths().x(), cell.lengths().x()));  // another list across y
  list.build(pk.particles, cell);
  table.assign_pairs(list.first(), list.second());
  ASSERT_NE(table.size(), first_size) << "the same list twice: the test would not test a change";
  ASSERT_GT(table.size(), 1000U);
  cell.set_shear_offset(offset);
  const long before = g_allocations.load();
  list.build(pk.particles, cell);
  table.assign_pairs(list.first(), list.second());
  const long allocations = g_allocations.load() - before;
  EXPECT_EQ(table.size(), first_size);
  EXPECT_EQ(allocations, 0) << "operator new calls in a rebuild";
}

}  // namespace
}  // namespace granheat
