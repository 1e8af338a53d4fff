#pragma once
// The contact pass of a time step on OpenMP threads (forces/contact_pass.hpp
// is the kernel): the pair list is cut into one contiguous chunk per thread;
// thread 0 accumulates into the particles' arrays, thread t > 0 into its own
// scratch, added afterwards in thread order. The result is deterministic for
// a given thread count and equals the one-thread result up to the order of
// floating-point sums. Besides forces and torques, the same pass optionally
//   - accumulates the fused conduction inflows and conductance sums
//     (ConductionInPass) for the explicit thermal integrator,
//   - records the conducting network (chunks concatenated in thread order,
//     so the network is the one a serial pass records),
//   - deposits half of each contact's dissipated energy on each grain
//     (shear heating).
// Measurements (ContactSums, ContactRecorder) use the serial
// compute_contact_forces with observers instead.
#include <vector>

#include "granheat/forces/contact_pass.hpp"
#include "granheat/thermal/thermal_network.hpp"

namespace granheat {

struct ThreadedPassRequest {
  int threads = 1;
  ConductionInPass conduction;                // conduction.fields == 0: no fused conduction
  std::vector<Real>* heat_sums = nullptr;     // HeatSums layout, filled when conduction is on
  ThermalNetwork* network = nullptr;          // recorded (cleared first) when set
  std::vector<Real>* heat_deposit = nullptr;  // += dissipated / 2 per grain of each contact, when set
  // The caller guarantees that p.force and p.torque are zero (Simulation:
  // the first kick zeroes them once it has used them), so the pass does not.
  bool forces_zeroed = false;
  // Request each block's j rows a block ahead (detail::prefetch_rows): the
  // same results; faster when the grains' arrays are far beyond the caches
  // (kPrefetchRowsFromGrains), slower when they are not.
  bool prefetch_rows = false;
};

// From this many grains on, Simulation asks the pass to prefetch the rows.
// Measured with granheat_bench hertz_heat, 1 thread (docs/bench.md, sixth
// round): 1e4 grains 2-4 % slower with it, 2e4 the same, 4e4 1-2 % faster,
// 1e5 3 % faster on a quiet host and 10-15 % under memory load.
inline constexpr std::size_t kPrefetchRowsFromGrains = 30000;

class ThreadedContactPass {
 public:
  // Zeroes (unless request.forces_zeroed) and accumulates p.force and p.torque; advances the contact
  // history by one step of length dt.
  ContactPassTotals run(Particles& p, const LeesEdwardsCell& cell, ContactTable& table, const ContactModel& model,
                        Real dt, const ThreadedPassRequest& request);

 private:
  struct Scratch {
    std::vector<Vec3> force, torque;
    std::vector<Real> heat_sums, deposit;
    ThermalNetwork network;
    ContactPassTotals totals;
    std::size_t low = 0;  // the smallest grain index the chunk touches (its sums are [low, n))
    bool clean = false;   // every sum above is zero (the reduction zeroes what it added)
  };
  std::vector<Scratch> scratch_;  // one per thread; thread 0 uses only its network and totals
};

}  // namespace granheat
