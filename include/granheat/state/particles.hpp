#pragma once
// Particles: structure-of-arrays grain state. No physics here.
//
// Velocities are lab-frame velocities (they include the mean shear flow
// gamma_dot (y - Ly/2) e_x). Positions are kept wrapped into the cell by
// LeesEdwardsCell::wrap. Grain index == grain id: grains are sorted in space
// once, when a sample is made (sort_spatially), not during a run.
#include <vector>

#include "granheat/core/types.hpp"

namespace granheat {

struct Particles {
  std::vector<Index> id;
  std::vector<Vec3> position;
  std::vector<Vec3> velocity;
  std::vector<Vec3> angular_velocity;
  std::vector<Vec3> force;
  std::vector<Vec3> torque;
  std::vector<Real> diameter;
  std::vector<Real> mass;
  std::vector<Real> inertia;        // moment of inertia m d^2 / 10 of a solid sphere
  std::vector<Real> conductivity;   // ks of each grain
  std::vector<Real> heat_capacity;  // C_i = m_i c_p (times the thermal time scale)

  [[nodiscard]] std::size_t size() const { return position.size(); }

  // Appends one grain at rest; mass and inertia from the density.
  void add(const Vec3& x, Real d, Real density, Real ks, Real cp);

  // Grains per unit volume times their volume (sum of pi d^3 / 6).
  [[nodiscard]] Real solid_volume() const;
  [[nodiscard]] Real max_diameter() const;
  [[nodiscard]] Real mean_diameter() const;
  [[nodiscard]] Real total_mass() const;

  // Reorders the grains along cells of width ~bin in the box [0, lengths)
  // (x fastest, then y, then z), so that grains close in space are close in
  // memory: the contact pass then reads neighbours from cache. Call before
  // anything indexes the grains (contacts, thermal state); ids follow the
  // new order.
  void sort_spatially(const Vec3& lengths, Real bin);
};

}  // namespace granheat
