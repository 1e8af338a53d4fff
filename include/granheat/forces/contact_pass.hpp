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
};

namespace detail {

template <bool Rolling, bool Twisting, class Observer>
ContactPassTotals contact_pass(Particles& p, const LeesEdwardsCell& cell, ContactTable& table,
                               const ContactModel& model, Real dt, Observer& observe) {
  ContactPassTotals totals;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.force[i].setZero();
    p.torque[i].setZero();
  }
  const std::size_t m = table.size();
  for (std::size_t c = 0; c < m; ++c) {
    const Index i = table.first[c], j = table.second[c];
    const PairImage img = cell.nearest_image(p.position[i], p.position[j]);
    const Real dist2 = img.branch.squaredNorm();
    const Real ri = 0.5 * p.diameter[i], rj = 0.5 * p.diameter[j];
    const Real reach = ri + rj;
    if (dist2 >= reach * reach) {
      table.reset_history(c);
      continue;
    }
    const Real dist = std::sqrt(dist2);
    const Real overlap = reach - dist;
    const Vec3 n = img.branch / dist;
    const Real dij = contact::pair_diameter(p.diameter[i], p.diameter[j]);
    const Real a = contact::contact_radius(dij, overlap);
    const Real mij = contact::reduced_mass(p.mass[i], p.mass[j]);
    const Real li = ri - 0.5 * overlap, lj = rj - 0.5 * overlap;
    const Vec3& wi = p.angular_velocity[i];
    const Vec3& wj = p.angular_velocity[j];

    const Vec3 v_rel =
        p.velocity[j] - p.velocity[i] + cell.relative_velocity_offset(img) - (li * wi + lj * wj).cross(n);
    const Real vn = v_rel.dot(n);
    const Vec3 vt = v_rel - vn * n;

    const Real fel = model.normal.elastic_force(a, overlap);
    const Real fn = model.normal.force(a, overlap, mij, vn);
    Real dissipated = (fel - fn) * vn * dt;  // damping power (fn - fel = -eta vn unless clamped)
    const Real a_prev = table.contact_radius[c];
    table.contact_radius[c] = a;
    const auto tang = model.tangential.update(table.tangential_displacement[c], n, vt, a, fn, mij, dt, a_prev);
    dissipated += tang.dissipated;
    if (model.tangential.damping_ratio > 0.0 && !tang.sliding)  // viscous part -eta_t vt of Ft
      dissipated -= (tang.force + model.tangential.youngs_modulus * a * table.tangential_displacement[c]).dot(vt) * dt;

    const Vec3 fn_vec = fn * n;
    const Vec3 f = fn_vec + tang.force;
    p.force[j] += f;
    p.force[i] -= f;
    // Torques of the tangential force about each centre: -l n x Ft.
    const Vec3 nxf = n.cross(tang.force);
    p.torque[i] -= li * nxf;
    p.torque[j] -= lj * nxf;

    Real elastic =
        model.normal.elastic_energy(a, overlap) + model.tangential.elastic_energy(table.tangential_displacement[c], a);
    if constexpr (Rolling || Twisting) {
      const Vec3 w = wj - wi;
      const Real w_n = w.dot(n);
      const Real kr = contact::rotational_stiffness(model.normal.youngs_modulus, a);
      if constexpr (Rolling) {
        const auto roll = model.rolling.update(table.rolling_angle[c], n, w - w_n * n, a, fn, dt, a_prev);
        p.torque[j] += roll.moment;
        p.torque[i] -= roll.moment;
        dissipated += roll.dissipated;
        elastic += 0.5 * kr * table.rolling_angle[c].squaredNorm();
      }
      if constexpr (Twisting) {
        const auto tw = model.twist.update(table.twist_angle[c], w_n, a, fn, dt, a_prev);
        p.torque[j] += tw.moment * n;
        p.torque[i] -= tw.moment * n;
        dissipated += tw.dissipated;
        elastic += 0.5 * kr * table.twist_angle[c] * table.twist_angle[c];
      }
    }
    totals.virial_yy += f.y() * img.branch.y();
    totals.virial_xy += f.x() * img.branch.y();
    totals.dissipated += dissipated;
    totals.virial_trace += fn * dist;  // Ft is normal to r_c
    ++totals.contacts;
    if constexpr (!std::is_same_v<Observer, NoObserver>) {
      observe(ContactRecord{c, i, j, img.branch, n, overlap, a, fn_vec, tang.force,
                            contact::conductance(a, p.conductivity[i], p.conductivity[j]), dissipated, elastic});
    }
  }
  return totals;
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
