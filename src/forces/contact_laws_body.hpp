// The contact laws of a block of touching pairs (stage 3 of the contact pass,
// include/granheat/forces/contact_laws.hpp), one pair per SIMD lane. Included
// once per instruction set by contact_laws_<isa>.cpp, which defines
// GRANHEAT_SIMD_NAMESPACE; everything here has internal linkage, so the
// kernels of different instruction sets share no out-of-line code (the
// SimdKernels.ShareNoInlineCode test checks the object files).
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "granheat/cell/lees_edwards_image.hpp"
#include "granheat/contact/conduction.hpp"
#include "granheat/core/lane_vec3.hpp"
#include "granheat/forces/contact_laws.hpp"

namespace granheat::detail::GRANHEAT_SIMD_NAMESPACE {

namespace {

[[gnu::always_inline]] inline void store(Real* x, Real* y, Real* z, std::size_t k, const LaneVec3& v) {
  x[k] = v.x;
  y[k] = v.y;
  z[k] = v.z;
}

template <bool Rolling, bool Twisting, bool Energy, bool TangentialDamping>
[[gnu::always_inline]] inline void contact_laws_loop(const ContactModel& model, const LawInputs& in, ContactBlock& b) {
  const std::size_t count = b.lanes;  // a multiple of the vector width
  const Real dt = in.dt, image_velocity = in.image_velocity;
  const Real ex = in.strain_rate[0], ey = in.strain_rate[1], ez = in.strain_rate[2];
#pragma omp simd
  for (std::size_t k = 0; k < count; ++k) {
    // Geometry: r_c = x_j - x_i, n = r_c / |r_c|, dn = (d_i + d_j)/2 - |r_c|,
    // a = sqrt(d_ij dn) (eq. 1), lever arms l = d/2 - dn/2.
    const LaneVec3 branch{b.rx[k], b.ry[k], b.rz[k]};
    const Real dist = std::sqrt(b.dist2[k]);
    const LaneVec3 n = branch * (1.0 / dist);
    const Real overlap = (0.5 * b.di[k] + 0.5 * b.dj[k]) - dist;
    const Real a = contact::contact_radius(contact::pair_diameter(b.di[k], b.dj[k]), overlap);
    const Real mij = contact::reduced_mass(b.mi[k], b.mj[k]);
    const Real li = 0.5 * b.di[k] - 0.5 * overlap, lj = 0.5 * b.dj[k] - 0.5 * overlap;
    const LaneVec3 wi{b.wix[k], b.wiy[k], b.wiz[k]};
    const LaneVec3 wj{b.wjx[k], b.wjy[k], b.wjz[k]};
    // Relative velocity of j's contact point w.r.t. i's, with the image's
    // velocity jump and the affine dilation (LeesEdwardsCell::relative_velocity_offset).
    const LaneVec3 offset{ex * branch.x + b.image_y[k] * image_velocity, ey * branch.y, ez * branch.z};
    const LaneVec3 v_rel = LaneVec3{b.dvx[k], b.dvy[k], b.dvz[k]} + offset - cross(li * wi + lj * wj, n);
    const Real vn = dot(v_rel, n);
    const LaneVec3 vt = v_rel - vn * n;

    const Real fel = model.normal.elastic_force(a, overlap);
    const Real fn = model.normal.force(a, overlap, mij, vn);
    Real dissipated = (fel - fn) * vn * dt;  // damping power (fn - fel = -eta vn unless clamped)
    const Real a_prev = b.a_prev[k];
    LaneVec3 disp{b.tx[k], b.ty[k], b.tz[k]};
    const auto tang = model.tangential.update_damped<TangentialDamping>(disp, n, vt, a, fn, mij, dt, a_prev);
    dissipated += tang.dissipated;
    if constexpr (TangentialDamping)  // viscous part -eta_t vt of Ft, while sticking
      dissipated -= tang.sliding ? 0.0 : dot(tang.force + model.tangential.youngs_modulus * a * disp, vt) * dt;
    // Torques of the tangential force about each centre: -l n x Ft.
    const LaneVec3 nxf = cross(n, tang.force);
    LaneVec3 torque_i = -(li * nxf), torque_j = -(lj * nxf);

    Real elastic = 0.0;
    if constexpr (Energy) elastic = model.normal.elastic_energy(a, overlap) + model.tangential.elastic_energy(disp, a);
    if constexpr (Rolling || Twisting) {
      const LaneVec3 w_rel = wj - wi;
      const Real w_n = dot(w_rel, n);
      [[maybe_unused]] const Real kr = contact::rotational_stiffness(model.normal.youngs_modulus, a);
      if constexpr (Rolling) {
        LaneVec3 psi{b.rox[k], b.roy[k], b.roz[k]};
        const auto roll = model.rolling.update(psi, n, w_rel - w_n * n, a, fn, dt, a_prev);
        torque_j += roll.moment;
        torque_i -= roll.moment;
        dissipated += roll.dissipated;
        if constexpr (Energy) elastic += 0.5 * kr * dot(psi, psi);
        store(b.rox, b.roy, b.roz, k, psi);
      }
      if constexpr (Twisting) {
        Real psi = b.twist[k];
        const auto tw = model.twist.update(psi, w_n, a, fn, dt, a_prev);
        torque_j += tw.moment * n;
        torque_i -= tw.moment * n;
        dissipated += tw.dissipated;
        if constexpr (Energy) elastic += 0.5 * kr * psi * psi;
        b.twist[k] = psi;
      }
    }
    const LaneVec3 f = fn * n + tang.force;  // on j from i

    store(b.tx, b.ty, b.tz, k, disp);
    store(b.nx, b.ny, b.nz, k, n);
    b.dist[k] = dist;
    b.overlap[k] = overlap;
    b.a[k] = a;
    b.fn[k] = fn;
    store(b.fx, b.fy, b.fz, k, f);
    store(b.ftx, b.fty, b.ftz, k, tang.force);
    store(b.tix, b.tiy, b.tiz, k, torque_i);
    store(b.tjx, b.tjy, b.tjz, k, torque_j);
    b.dissipated[k] = dissipated;
    if constexpr (Energy) b.elastic[k] = elastic;
  }
}

// One loop or the other: with the tangential damping off (the default), the
// loop computes neither its square root nor its dissipation.
template <bool Rolling, bool Twisting, bool Energy>
void contact_laws(const ContactModel& model_in, const LawInputs& in, ContactBlock& b) {
  const ContactModel model = model_in;  // a local copy: the stores into b cannot alias it
  if (model.tangential.damping_ratio > 0.0)
    contact_laws_loop<Rolling, Twisting, Energy, true>(model, in, b);
  else
    contact_laws_loop<Rolling, Twisting, Energy, false>(model, in, b);
}

// The touching pairs' slots, grains and geometry (b.pair_touching) at
// places k = 0, 1, ... in pair order, and their count. Plain copies: every
// instruction set gives the same block.
void pack_touching(const PairGeometryInputs& in, std::size_t pairs, ContactBlock& b) {
  std::size_t m = 0, q = 0;
#if defined(__AVX2__)
  // Four pairs at a time: their touching flags as a 4-bit mask pick a
  // permutation that moves the touching lanes to the front, stored at m
  // (the lanes after them are overwritten by the next group, or lie past
  // b.count). The index tables: for each mask, the 32-bit lanes to take.
  struct LeftPack {
    alignas(32) std::int32_t wide[16][8];    // 64-bit lanes (pairs of 32-bit ones)
    alignas(32) std::int32_t narrow[16][8];  // 32-bit lanes (the first 4)
  };
  static constexpr LeftPack kPack = [] {
    LeftPack t{};
    for (std::size_t mask = 0; mask < 16; ++mask) {
      std::size_t to = 0;
      for (std::int32_t lane = 0; lane < 4; ++lane) {
        if ((mask >> lane & 1U) == 0) continue;
        t.wide[mask][2 * to] = 2 * lane;
        t.wide[mask][2 * to + 1] = 2 * lane + 1;
        t.narrow[mask][to] = lane;
        ++to;
      }
    }
    return t;
  }();
  const __m256i zero = _mm256_setzero_si256();
  const __m256i lane_slot = _mm256_set_epi64x(3, 2, 1, 0);
  for (; q + 4 <= pairs; q += 4) {
    const __m256i touching = _mm256_load_si256(reinterpret_cast<const __m256i*>(b.pair_touching + q));
    const int mask = _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpgt_epi64(touching, zero)));
    const __m256i wide = _mm256_load_si256(reinterpret_cast<const __m256i*>(kPack.wide[mask]));
    const __m256i narrow = _mm256_load_si256(reinterpret_cast<const __m256i*>(kPack.narrow[mask]));
    auto pack_real = [&](const Real* from, Real* to) {
      const __m256 v = _mm256_castpd_ps(_mm256_load_pd(from + q));
      _mm256_storeu_pd(to + m, _mm256_castps_pd(_mm256_permutevar8x32_ps(v, wide)));
    };
    pack_real(b.pair_rx, b.rx);
    pack_real(b.pair_ry, b.ry);
    pack_real(b.pair_rz, b.rz);
    pack_real(b.pair_dist2, b.dist2);
    pack_real(b.pair_image_y, b.image_y);
    const __m256i slot = _mm256_add_epi64(
        _mm256_set1_epi64x(static_cast<long long>(in.first_slot) + static_cast<long long>(q)), lane_slot);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(b.slot + m), _mm256_permutevar8x32_epi32(slot, wide));
    auto pack_index = [&](const Index* from, Index* to) {
      const __m256i v = _mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(from + q)));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(to + m),
                       _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(v, narrow)));
    };
    pack_index(in.first, b.i);
    pack_index(in.second, b.j);
    m += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mask)));
  }
#endif
  // Stores at m whether or not the pair touches (a branch would be
  // unpredictable); the next pair overwrites a pair that does not.
  for (; q < pairs; ++q) {
    b.slot[m] = in.first_slot + q;
    b.i[m] = in.first[q];
    b.j[m] = in.second[q];
    b.rx[m] = b.pair_rx[q];
    b.ry[m] = b.pair_ry[q];
    b.rz[m] = b.pair_rz[q];
    b.dist2[m] = b.pair_dist2[q];
    b.image_y[m] = b.pair_image_y[q];
    m += static_cast<std::size_t>(b.pair_touching[q]);
  }
  b.count = m;
  // The laws run on whole vectors: the lanes up to the next multiple of the
  // widest one repeat the last touching pair (gather_motion fills them
  // too), so that they compute that pair's finite numbers, which nothing
  // reads.
  const std::size_t lanes = (m + kWidestVector - 1) / kWidestVector * kWidestVector;
  for (std::size_t k = m; k < lanes; ++k) {
    b.slot[k] = b.slot[m - 1];
    b.i[k] = b.i[m - 1];
    b.j[k] = b.j[m - 1];
    b.rx[k] = b.rx[m - 1];
    b.ry[k] = b.ry[m - 1];
    b.rz[k] = b.rz[m - 1];
    b.dist2[k] = b.dist2[m - 1];
    b.image_y[k] = b.image_y[m - 1];
  }
  b.lanes = lanes;
}

void pair_geometry(const PairGeometryInputs& in, std::size_t pairs, ContactBlock& b) {
  const Real* x = in.position;
  const Real* diameter = in.diameter;
  const Index* first = in.first;
  const Index* second = in.second;
  const Real* radius = in.contact_radius;
  const LeesEdwardsImages images = in.images;
  std::int64_t separated = 0;
#pragma omp simd reduction(| : separated)
  for (std::size_t q = 0; q < pairs; ++q) {
    const Index i = first[q], j = second[q];
    const Index xi = 3 * i, xj = 3 * j;  // 32-bit offsets, for the gathers
    Real dx = x[xj] - x[xi];
    Real dy = x[xj + 1] - x[xi + 1];
    Real dz = x[xj + 2] - x[xi + 2];
    const Real k = images.to_nearest(dx, dy, dz);
    const Real dist2 = (dx * dx + dy * dy) + dz * dz;  // as Eigen's squaredNorm
    const Real reach = 0.5 * diameter[i] + 0.5 * diameter[j];
    b.pair_rx[q] = dx;
    b.pair_ry[q] = dy;
    b.pair_rz[q] = dz;
    b.pair_dist2[q] = dist2;
    b.pair_image_y[q] = std::abs(k) < 1e9 ? k + 0.0 : 0.0;  // k is NaN only for a blown-up grain; + 0: no -0
    const bool touching = dist2 < reach * reach;
    b.pair_touching[q] = touching ? 1 : 0;
    separated |= static_cast<std::int64_t>(!touching) & static_cast<std::int64_t>(radius[q] != 0.0);
  }
  b.any_separated = separated != 0;
  pack_touching(in, pairs, b);
}

// Stage 3b (ConductionKernel): with one conductivity, H_c = 2 a ks without
// reading the grains' ks (a template parameter, so that no lane selects
// between both formulas).
template <std::size_t Fields, bool Uniform>
void conduction(const ConductionInputs& in, ContactBlock& b) {
  constexpr std::size_t kRow = Fields + 1;
  // Plain arrays: std::array's operator[], when the compiler does not inline
  // it (-O1 under the sanitizers), would be a weak symbol compiled for this
  // instruction set (SimdKernels.ShareNoInlineCode).
  constexpr std::size_t kLength = Fields > 0 ? Fields : 1;
  const Real* theta[kLength] = {};
  Real gx[kLength] = {}, gy[kLength] = {}, gz[kLength] = {};
  for (std::size_t f = 0; f < Fields; ++f) {
    theta[f] = in.theta + f * in.grains;
    gx[f] = in.gradient[f][0];
    gy[f] = in.gradient[f][1];
    gz[f] = in.gradient[f][2];
  }
  const Real ks = in.uniform_conductivity;
  const std::size_t count = b.lanes;  // (the lanes after b.count repeat a pair)
  Real* row = b.heat_flow;
#pragma omp simd
  for (std::size_t k = 0; k < count; ++k) {
    const Real h = Uniform ? 2.0 * b.a[k] * ks : contact::conductance(b.a[k], b.ks_i[k], b.ks_j[k]);  // eq. 4
    b.conductance[k] = h;
    if constexpr (Fields > 0) {
      const Index i = b.i[k], j = b.j[k];
      for (std::size_t f = 0; f < Fields; ++f)
        row[k * kRow + f] = contact::heat_flow(h, LaneVec3{gx[f], gy[f], gz[f]}, LaneVec3{b.rx[k], b.ry[k], b.rz[k]},
                                               theta[f][j], theta[f][i]);
      row[k * kRow + Fields] = h;
    }
  }
}

template <int Flags>
constexpr ContactLawsKernel kernel_for() {
  return &contact_laws<(Flags & 1) != 0, (Flags & 2) != 0, (Flags & 4) != 0>;
}

template <int... F>
constexpr auto make_table(std::integer_sequence<int, F...> /*unused*/) {
  return std::array<ContactLawsKernel, sizeof...(F)>{kernel_for<F>()...};
}

}  // namespace

PairGeometryKernel pair_geometry_kernel() { return &pair_geometry; }

ConductionKernel conduction_kernel(std::size_t fields, bool uniform) {
  static_assert(kMaxFusedFields == 3);
  switch (fields) {
    case 0: return uniform ? &conduction<0, true> : &conduction<0, false>;
    case 1: return uniform ? &conduction<1, true> : &conduction<1, false>;
    case 2: return uniform ? &conduction<2, true> : &conduction<2, false>;
    case 3: return uniform ? &conduction<3, true> : &conduction<3, false>;
    default: return nullptr;
  }
}

// The 8 kernels of this instruction set, indexed by rolling | twisting << 1 |
// energy << 2 (detail::select_contact_kernels).
const ContactLawsKernel* kernel_table() {
  static constexpr auto table = make_table(std::make_integer_sequence<int, 8>{});
  return table.data();
}

}  // namespace granheat::detail::GRANHEAT_SIMD_NAMESPACE
