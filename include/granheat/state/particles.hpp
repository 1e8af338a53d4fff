#pragma once
// Particles: structure-of-arrays grain state. No physics here.
//
// Velocities are lab-frame velocities (they include the mean shear flow
// gamma_dot (y - Ly/2) e_x). Positions are kept wrapped into the cell by
// LeesEdwardsCell::wrap. Grains are sorted in space when a sample is made
// (sort_spatially: index == id) and again every numerics.sort_every steps
// of a run (Simulation::sort_grains), so the index of a grain may change;
// its id does not.
#include <vector>

#include "granheat/core/permute.hpp"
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
  std::vector<Real> inertia;       // moment of inertia m d^2 / 10 of a solid sphere
  std::vector<Real> conductivity;  // ks of each grain
  std::vector<Real>
      heat_capacity;  // m_i c_p: the grain's heat capacity (the thermal model's C_i, times thermal.time_scale)

  [[nodiscard]] std::size_t size() const { return position.size(); }

  // Every per-grain array by name, for a checkpoint's writer or reader
  // (app/checkpoint.cpp): fields.array(name, array, n) for n grains.
  template <class Self, class Fields>
  static void fields(Self& p, Fields& f, std::size_t n) {
    f.array("id", p.id, n);
    f.array("position", p.position, n);
    f.array("velocity", p.velocity, n);
    f.array("angular_velocity", p.angular_velocity, n);
    f.array("force", p.force, n);
    f.array("torque", p.torque, n);
    f.array("diameter", p.diameter, n);
    f.array("mass", p.mass, n);
    f.array("inertia", p.inertia, n);
    f.array("conductivity", p.conductivity, n);
    f.array("heat_capacity", p.heat_capacity, n);
  }

  // Appends one grain at rest; mass and inertia from the density.
  void add(const Vec3& x, Real d, Real density, Real ks, Real cp);

  // Grains per unit volume times their volume (sum of pi d^3 / 6).
  [[nodiscard]] Real solid_volume() const;
  [[nodiscard]] Real max_diameter() const;
  [[nodiscard]] Real mean_diameter() const;
  [[nodiscard]] Real total_mass() const;

  // The order along cells of width ~bin in the box [0, lengths), so that
  // grains close in space are close in memory and the contact pass reads
  // neighbours from cache: order[k] is the grain that goes to index k.
  // Lexicographic, the axis with the most cells slowest (the layers of the
  // other two, the memory distance to a grain's neighbours in the next
  // layer, are then the smallest); equal counts keep x fastest, then y, then
  // z (x, the shear direction, fastest: the mean flow moves a grain along
  // its row).
  [[nodiscard]] std::vector<std::size_t> spatial_order(const Vec3& lengths, Real bin) const;
  // The same order into scratch.order (scratch.key holds the cells): no
  // allocation once both have the grains' count.
  void spatial_order(const Vec3& lengths, Real bin, PermutationScratch& scratch) const;
  // Every grain's data, id included, moves from index order[k] to k, in
  // place (`moved`: granheat::permute).
  void permute(const std::vector<std::size_t>& order);
  void permute(const std::vector<std::size_t>& order, std::vector<char>& moved);
  // permute(spatial_order(...)), then ids renumbered to the new indices:
  // for a new sample, before anything indexes the grains.
  void sort_spatially(const Vec3& lengths, Real bin);
};

}  // namespace granheat
