#include "granheat/forces/network_recorder.hpp"

#include <cmath>

#include "granheat/contact/conduction.hpp"
#include "granheat/contact/hertz.hpp"

namespace granheat {

void record_conduction_network(const Particles& p, const LeesEdwardsCell& cell, const ContactTable& table,
                               ThermalNetwork& network) {
  network.clear();
  const NetworkRecorder record{&network};
  for (std::size_t c = 0; c < table.size(); ++c) {
    const Index i = table.first[c], j = table.second[c];
    const PairImage img = cell.nearest_image(p.position[i], p.position[j]);
    const Real dist2 = img.branch.squaredNorm();
    const Real reach = 0.5 * p.diameter[i] + 0.5 * p.diameter[j];  // as in the contact pass
    if (dist2 >= reach * reach) continue;
    // The contact's geometry and conductance; no forces, no energies.
    const Real dist = std::sqrt(dist2);
    const Real overlap = reach - dist;
    const Real a = contact::contact_radius(contact::pair_diameter(p.diameter[i], p.diameter[j]), overlap);
    const Real h = contact::conductance(a, p.conductivity[i], p.conductivity[j]);
    record(ContactRecord{c, i, j, img.branch, img.branch * (1.0 / dist), overlap, a, Vec3::Zero(), Vec3::Zero(), h, 0.0,
                         0.0});
  }
}

}  // namespace granheat
