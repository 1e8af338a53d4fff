#pragma once
// THE contact loop: geometry -> laws -> forces, torques, and per-contact
// records for the measurements and the heat flows (one pass over the pairs).
//
// For each listed pair (i < j) with j at its nearest Lees-Edwards image:
//   r_c = x_j - x_i, n = r_c/|r_c|, dn = (d_i + d_j)/2 - |r_c| (> 0: contact)
//   lever arms l = d/2 - dn/2 (so that torques conserve angular momentum)
//   relative velocity of j's contact point w.r.t. i's:
//     v = v_j - v_i + (image jump + affine dilation) - (l_i w_i + l_j w_j) x n
// The force on j from i is F = Fn n + Ft; i receives -F.
// The Observer is called once per contact with a ContactRecord; use
// NoObserver when nothing is measured (it compiles away).
#include <cmath>
#include <type_traits>
#include <utility>

#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/contact/conduction.hpp"
#include "granheat/contact/contact_model.hpp"
#include "granheat/contact/contact_table.hpp"
#include "granheat/state/particles.hpp"

namespace granheat {

struct ContactRecord {
  std::size_t slot;  // index in the ContactTable
  Index i, j;
  Vec3 branch;            // r_c
  Vec3 normal;            // n
  Real overlap;           // dn
  Real contact_radius;    // a
  Vec3 normal_force;      // on j from i (elastic + damping, clamped)
  Vec3 tangential_force;  // on j from i
  Real conductance;       // H_c (eq. 4)
  Real dissipated;        // energy dissipated at this contact in this step
  Real elastic_energy;    // stored in the normal, tangential, rolling and twist springs
};

struct NoObserver {
  void operator()(const ContactRecord&) const {}
};

struct ContactPassTotals {
  Real virial_yy = 0.0;     // sum_c F_y r_y (V sigma_yy of the contacts)
  Real virial_xy = 0.0;     // sum_c F_x r_y (V sigma_xy of the contacts)
  Real dissipated = 0.0;    // energy dissipated at all contacts in this step
  Real virial_trace = 0.0;  // sum_c F . r_c (3 V p of the contacts)
  Index contacts = 0;
  ContactPassTotals& operator+=(const ContactPassTotals& o) {
    virial_yy += o.virial_yy;
    virial_xy += o.virial_xy;
    dissipated += o.dissipated;
    virial_trace += o.virial_trace;
    contacts += o.contacts;
    return *this;
  }
};

// Fused conduction (PHYSICS.md 4-5): with the forces, the pass accumulates
// every grain's conductive heat inflow for the current theta,
//   flow[f N + i] += H_c (G_f . r_c + theta_j - theta_i), and -= for j,
// and the conductance sum sum_c H_c of each grain (the explicit
// integrator's Gershgorin bound), so that the thermal step needs no second
// pass over the contacts.
struct ConductionInPass {
  const Real* theta = nullptr;     // field-major, fields * grains
  const Vec3* gradient = nullptr;  // G_f
  std::size_t fields = 0;
  std::size_t grains = 0;
};

// Where one thread accumulates its per-grain sums: thread 0 straight into the
// particles' arrays (and the caller's heat arrays), the others into scratch
// that is added afterwards in thread order (deterministic for a given thread
// count).
struct PassSinks {
  Vec3* force = nullptr;
  Vec3* torque = nullptr;
  Real* heat_flow = nullptr;        // fields * grains (fused conduction only)
  Real* conductance_sum = nullptr;  // grains (fused conduction only)
};

namespace detail {

// Pairs [begin, end) of the table; per-grain sums go to `out` (zeroed by the
// caller). Conduct: accumulate the fused heat flows of `heat`.
template <bool Rolling, bool Twisting, bool Conduct, class Observer>
ContactPassTotals contact_range(const Particles& p, const LeesEdwardsCell& cell, ContactTable& table,
                                const ContactModel& model, Real dt, std::size_t begin, std::size_t end,
                                const PassSinks& out, const ConductionInPass& heat, Observer& observe) {
  constexpr bool kRecord = !std::is_same_v<Observer, NoObserver>;
  // The stored elastic energy, unless the observer says it never reads it.
  constexpr bool kEnergy = kRecord && !requires { Observer::skips_elastic_energy; };
  ContactPassTotals totals;
  const Vec3 strain_rate = cell.strain_rate();
  const Real image_velocity = cell.image_velocity();
  const Vec3* x = p.position.data();
  const Vec3* v = p.velocity.data();
  const Vec3* w = p.angular_velocity.data();
  const Real* diameter = p.diameter.data();
  const Real* mass = p.mass.data();
  const Real* ks = p.conductivity.data();
  for (std::size_t c = begin; c < end; ++c) {
    const Index i = table.first[c], j = table.second[c];
    const PairImage img = cell.nearest_image(x[i], x[j]);
    const Real dist2 = img.branch.squaredNorm();
    const Real ri = 0.5 * diameter[i], rj = 0.5 * diameter[j];
    const Real reach = ri + rj;
    if (dist2 >= reach * reach) {
      if (table.contact_radius[c] != 0.0) table.reset_history(c);  // history is zero once reset
      continue;
    }
    const Real dist = std::sqrt(dist2);
    const Real overlap = reach - dist;
    const Vec3 n = img.branch * (1.0 / dist);
    const Real dij = contact::pair_diameter(diameter[i], diameter[j]);
    const Real a = contact::contact_radius(dij, overlap);
    const Real mij = contact::reduced_mass(mass[i], mass[j]);
    const Real li = ri - 0.5 * overlap, lj = rj - 0.5 * overlap;
    const Vec3& wi = w[i];
    const Vec3& wj = w[j];

    const Vec3 v_rel = v[j] - v[i] + LeesEdwardsCell::relative_velocity_offset(img, strain_rate, image_velocity) -
                       (li * wi + lj * wj).cross(n);
    const Real vn = v_rel.dot(n);
    const Vec3 vt = v_rel - vn * n;

    const Real fel = model.normal.elastic_force(a, overlap);
    const Real fn = model.normal.force(a, overlap, mij, vn);
    Real dissipated = (fel - fn) * vn * dt;  // damping power (fn - fel = -eta vn unless clamped)
    const Real a_prev = table.contact_radius[c];
    table.contact_radius[c] = a;
    Vec3& disp = table.tangential_displacement[c];
    const auto tang = model.tangential.update(disp, n, vt, a, fn, mij, dt, a_prev);
    dissipated += tang.dissipated;
    if (model.tangential.damping_ratio > 0.0 && !tang.sliding)  // viscous part -eta_t vt of Ft
      dissipated -= (tang.force + model.tangential.youngs_modulus * a * disp).dot(vt) * dt;

    const Vec3 fn_vec = fn * n;
    const Vec3 f = fn_vec + tang.force;
    out.force[j] += f;
    out.force[i] -= f;
    // Torques of the tangential force about each centre: -l n x Ft.
    const Vec3 nxf = n.cross(tang.force);
    out.torque[i] -= li * nxf;
    out.torque[j] -= lj * nxf;

    Real elastic = 0.0;
    if constexpr (kEnergy) elastic = model.normal.elastic_energy(a, overlap) + model.tangential.elastic_energy(disp, a);
    if constexpr (Rolling || Twisting) {
      const Vec3 w_rel = wj - wi;
      const Real w_n = w_rel.dot(n);
      [[maybe_unused]] const Real kr = contact::rotational_stiffness(model.normal.youngs_modulus, a);
      if constexpr (Rolling) {
        const auto roll = model.rolling.update(table.rolling_angle[c], n, w_rel - w_n * n, a, fn, dt, a_prev);
        out.torque[j] += roll.moment;
        out.torque[i] -= roll.moment;
        dissipated += roll.dissipated;
        if constexpr (kEnergy) elastic += 0.5 * kr * table.rolling_angle[c].squaredNorm();
      }
      if constexpr (Twisting) {
        const auto tw = model.twist.update(table.twist_angle[c], w_n, a, fn, dt, a_prev);
        out.torque[j] += tw.moment * n;
        out.torque[i] -= tw.moment * n;
        dissipated += tw.dissipated;
        if constexpr (kEnergy) elastic += 0.5 * kr * table.twist_angle[c] * table.twist_angle[c];
      }
    }
    totals.virial_yy += f.y() * img.branch.y();
    totals.virial_xy += f.x() * img.branch.y();
    totals.dissipated += dissipated;
    totals.virial_trace += fn * dist;  // Ft is normal to r_c
    ++totals.contacts;
    Real conductance = 0.0;
    if constexpr (kRecord || Conduct) conductance = contact::conductance(a, ks[i], ks[j]);
    if constexpr (Conduct) {
      out.conductance_sum[i] += conductance;
      out.conductance_sum[j] += conductance;
      for (std::size_t k = 0; k < heat.fields; ++k) {
        const Real* th = heat.theta + k * heat.grains;
        const Real inflow_i = conductance * (heat.gradient[k].dot(img.branch) + th[j] - th[i]);  // heat into i
        out.heat_flow[k * heat.grains + i] += inflow_i;
        out.heat_flow[k * heat.grains + j] -= inflow_i;
      }
    }
    if constexpr (kRecord) {
      observe(ContactRecord{c, i, j, img.branch, n, overlap, a, fn_vec, tang.force, conductance, dissipated, elastic});
    }
  }
  return totals;
}

template <bool Rolling, bool Twisting, class Observer>
ContactPassTotals contact_pass(Particles& p, const LeesEdwardsCell& cell, ContactTable& table,
                               const ContactModel& model, Real dt, Observer& observe) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.force[i].setZero();
    p.torque[i].setZero();
  }
  const PassSinks out{p.force.data(), p.torque.data(), nullptr, nullptr};
  return contact_range<Rolling, Twisting, false>(p, cell, table, model, dt, 0, table.size(), out, ConductionInPass{},
                                                 observe);
}

}  // namespace detail

// Zeroes and accumulates p.force and p.torque; advances the contact history
// by one step of length dt.
template <class Observer = NoObserver>
ContactPassTotals compute_contact_forces(Particles& p, const LeesEdwardsCell& cell, ContactTable& table,
                                         const ContactModel& model, Real dt, Observer&& observe = {}) {
  if (model.use_rolling && model.use_twisting)
    return detail::contact_pass<true, true>(p, cell, table, model, dt, observe);
  if (model.use_rolling) return detail::contact_pass<true, false>(p, cell, table, model, dt, observe);
  if (model.use_twisting) return detail::contact_pass<false, true>(p, cell, table, model, dt, observe);
  return detail::contact_pass<false, false>(p, cell, table, model, dt, observe);
}

}  // namespace granheat
