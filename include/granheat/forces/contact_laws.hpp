#pragma once
// Stage 3 of the contact pass (forces/contact_pass.hpp): the contact laws for
// a block of touching pairs, one pair per SIMD lane.
//
// The laws are compiled once per instruction set (src/forces/contact_laws_*.cpp:
// baseline x86-64 / SSE2, AVX2, AVX-512) and the widest one the CPU
// runs is picked at the first call, so that a portable build gets the
// machine's vector width. GRANHEAT_SIMD=generic|avx2|avx512 in the
// environment forces one (an unknown or unsupported name is an error).
// Every pass (threaded or observed) uses the same kernel, so results are
// deterministic on a machine; kernels of different instruction sets agree
// bitwise: no FMA contraction (-ffp-contract=off), no reassociation, the
// sums over contacts done afterwards in pair order (tests/test_simd_kernels.cpp).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "granheat/cell/lees_edwards_image.hpp"
#include "granheat/contact/contact_model.hpp"
#include "granheat/core/types.hpp"

namespace granheat {

namespace detail {

// Listed pairs per block, at most 256 (places are bytes): the per-block
// overheads fall with the size, up to where the block's arrays start to
// alias (the sizes tried: docs/bench.md, "What the code's choices rest on").
inline constexpr std::size_t kContactBlock = 192;
// The length of ContactBlock's arrays: a cache line more than a block, so
// that they do not lie a multiple of 4 KB (nor 2 KB) apart, and the loads of
// one do not wait on stores to another (4 KB aliasing).
inline constexpr std::size_t kBlockArray = kContactBlock + 8;
inline constexpr std::size_t kWidestVector = 8;  // doubles in an AVX-512 register
static_assert(kContactBlock % kWidestVector == 0);
inline constexpr std::size_t kMaxFusedFields = 3;  // temperature fields of the fused conduction (one per axis)

// The touching pairs of one block of the pair list, as plain arrays
// (aligned, so that the vector loops split the same way at every call).
struct alignas(64) ContactBlock {
  // 1. geometry of every pair of the block, at its place q (PairGeometryKernel)
  Real pair_rx[kBlockArray], pair_ry[kBlockArray], pair_rz[kBlockArray], pair_dist2[kBlockArray];
  // 64-bit, as the doubles, so that the kernel's loop is one pair per lane
  // of a double vector (with narrower types, GCC widens it to 32 pairs and
  // spills).
  Real pair_image_y[kBlockArray];
  std::int64_t pair_touching[kBlockArray];
  // Below: the touching pairs k < count, in pair order. The kernel copies
  // their slots, grains and geometry here (a SIMD left-pack with AVX2).
  std::size_t slot[kBlockArray];
  Index i[kBlockArray], j[kBlockArray];
  Real image_y[kBlockArray];
  Real rx[kBlockArray], ry[kBlockArray], rz[kBlockArray], dist2[kBlockArray];
  // 2. the grains, their motion and the pair's history (gather_motion; the
  // laws write the updated history over it)
  Real di[kBlockArray], dj[kBlockArray], mi[kBlockArray], mj[kBlockArray];
  Real dvx[kBlockArray], dvy[kBlockArray], dvz[kBlockArray];  // v_j - v_i
  Real wix[kBlockArray], wiy[kBlockArray], wiz[kBlockArray];
  Real wjx[kBlockArray], wjy[kBlockArray], wjz[kBlockArray];
  Real tx[kBlockArray], ty[kBlockArray], tz[kBlockArray];  // tangential displacement
  Real rox[kBlockArray], roy[kBlockArray], roz[kBlockArray], twist[kBlockArray];
  Real a_prev[kBlockArray], ks_i[kBlockArray], ks_j[kBlockArray];
  // 3. results (contact laws)
  Real nx[kBlockArray], ny[kBlockArray], nz[kBlockArray];
  Real dist[kBlockArray], overlap[kBlockArray], a[kBlockArray], fn[kBlockArray];
  Real fx[kBlockArray], fy[kBlockArray], fz[kBlockArray];     // force on j
  Real ftx[kBlockArray], fty[kBlockArray], ftz[kBlockArray];  // its tangential part
  Real tix[kBlockArray], tiy[kBlockArray], tiz[kBlockArray];  // torque on i
  Real tjx[kBlockArray], tjy[kBlockArray], tjz[kBlockArray];  // torque on j
  Real dissipated[kBlockArray], conductance[kBlockArray], elastic[kBlockArray];
  // 3b. the fused conduction's heat flows (ConductionKernel): pair k's row
  // from k * (fields + 1) on, the heat into i of each field, then H_c.
  Real heat_flow[kBlockArray * (kMaxFusedFields + 1)];

  // (The scalars after the arrays, so that the arrays of doubles start on
  // cache lines: the vector loops then split the same way, checked below.)
  // Some pair of the block separated this step (not touching, with a
  // contact radius from the last step): its history must be reset.
  bool any_separated = false;
  std::size_t count = 0;  // touching pairs in the block
  // count rounded up to whole vectors of the widest kernel: the laws run on
  // all of them (the extra lanes repeat the block's last touching pair, and
  // nothing reads their results), so that no pair goes through a scalar
  // remainder loop.
  std::size_t lanes = 0;

  // (No constructor: `ContactBlock b;` leaves the arrays unset, and each
  // pass makes one. The kernels read only what the stages before them
  // wrote, up to b.lanes.)
};
static_assert(offsetof(ContactBlock, pair_touching) % 64 == 0 && offsetof(ContactBlock, rx) % 64 == 0 &&
              offsetof(ContactBlock, di) % 64 == 0 && offsetof(ContactBlock, nx) % 64 == 0 &&
              offsetof(ContactBlock, elastic) % 64 == 0 && offsetof(ContactBlock, heat_flow) % 64 == 0 &&
              kBlockArray * sizeof(Real) % 64 == 0);

// What the laws need besides the model and the block (plain numbers, so
// that the instruction-set kernels share no inline code with the rest).
struct LawInputs {
  Real strain_rate[3] = {0.0, 0.0, 0.0};  // dL/dt / L per axis
  Real image_velocity = 0.0;              // gamma_dot Ly
  Real dt = 0.0;
};

using ContactLawsKernel = void (*)(const ContactModel& model, const LawInputs& in, ContactBlock& b);

// Stage 1's geometry (contact_pass.hpp, gather_touching), compiled per
// instruction set like the laws: for every listed pair q of a block, the
// nearest Lees-Edwards image of j seen from i (LeesEdwardsImages, the
// arithmetic of LeesEdwardsCell::nearest_image), its squared distance and whether the
// grains touch, into b.pair_*, and whether one of them separated this step
// (b.any_separated); one pair per lane, the grains' numbers gathered from
// the arrays. Then the touching pairs' slots, grains and geometry at places
// k < b.count (b.slot, b.i, b.j, b.rx, ...).
struct PairGeometryInputs {
  const Real* position = nullptr;  // 3 per grain
  const Real* diameter = nullptr;
  const Index* first = nullptr;  // the pairs of the block (i < j)
  const Index* second = nullptr;
  const Real* contact_radius = nullptr;  // the pairs' a of the last step (0: not touching then)
  std::size_t first_slot = 0;            // the table slot of the block's first pair
  LeesEdwardsImages images;              // the cell's (LeesEdwardsCell::images)
};
using PairGeometryKernel = void (*)(const PairGeometryInputs& in, std::size_t pairs, ContactBlock& b);
PairGeometryKernel pair_geometry_kernel();

// Stage 3b, when the pass needs the conductances (the fused conduction,
// observers), compiled per instruction set like the laws: each touching
// pair's H_c (eq. 4) from the laws' contact radius into b.conductance and,
// with temperature fields, its heat into i of each field f (eq. 5 with the
// imposed gradient, PHYSICS.md 4-5),
//   q_f = H_c ((G_f . r_c) + theta_f[j] - theta_f[i]),
// then H_c, into its row of b.heat_flow. One pair per lane (the grains'
// theta gathered), so that stage 4 only adds the rows to the grains'
// HeatSums rows (i: + the row; j: - the flows, + H_c).
struct ConductionInputs {
  // >= 0: every grain has this conductivity (b.ks_i and b.ks_j are not
  // read); otherwise gather_motion has put the grains' ks there.
  Real uniform_conductivity = -1.0;
  const Real* theta = nullptr;  // field-major, fields * grains
  std::size_t grains = 0;
  Real gradient[kMaxFusedFields][3] = {};  // G_f
};
using ConductionKernel = void (*)(const ConductionInputs& in, ContactBlock& b);

// The kernels a contact pass runs for one contact model, of the instruction
// set in use: selected once for the model (select_contact_kernels; the
// threaded pass keeps them, and selects again only when the model's laws or
// the instruction set change), so that the pass's blocks call them through
// these pointers without a dispatch of their own.
struct ContactKernels {
  // The model's laws (its rolling and twisting), without and with the
  // stored elastic energy (b.elastic, for observers).
  ContactLawsKernel laws = nullptr;
  ContactLawsKernel laws_with_energy = nullptr;
  PairGeometryKernel geometry = nullptr;
  // [fields][uniform]: 0 (conductances only) to kMaxFusedFields fields, with
  // per-grain conductivities (0) or one (1, in.uniform_conductivity >= 0).
  ConductionKernel conduction[kMaxFusedFields + 1][2] = {};
  // What they were selected for.
  bool rolling = false, twisting = false;
  unsigned selection = 0;  // simd_selection() then

  [[nodiscard]] bool selected_for(const ContactModel& model) const;
};
ContactKernels select_contact_kernels(const ContactModel& model);
// Counts the choices of instruction set (the first, then each
// select_simd_kernel): kernels selected under another count are stale.
unsigned simd_selection();

inline bool ContactKernels::selected_for(const ContactModel& model) const {
  return geometry != nullptr && rolling == model.use_rolling && twisting == model.use_twisting &&
         selection == simd_selection();
}

}  // namespace detail

// The instruction sets whose kernels this CPU runs ("generic" first), the
// one in use, and a way to choose (tests, benchmarks; throws Error for a
// name that is not available).
std::vector<std::string> available_simd_kernels();
std::string simd_kernel();
void select_simd_kernel(const std::string& name);

}  // namespace granheat
