#include "granheat/contact/contact_model.hpp"

#include "granheat/scenario/config.hpp"

namespace granheat {

ContactModel ContactModel::from_material(const MaterialConfig& m, Real zeta) {
  ContactModel c;
  c.normal = {m.youngs_modulus, zeta};
  c.tangential = {m.youngs_modulus, m.friction, m.tangential_damping};
  c.rolling = {m.youngs_modulus, m.rolling_limit};
  c.twist = {m.youngs_modulus, m.twisting_limit, m.friction};
  c.use_rolling = m.rolling;
  c.use_twisting = m.twisting;
  return c;
}

}  // namespace granheat
