#include "granheat/scenario/model_from_config.hpp"

namespace granheat {

ContactModel contact_model_from(const MaterialConfig& m, Real damping_ratio) {
  ContactModel c;
  c.normal = {m.youngs_modulus, damping_ratio};
  c.tangential = {m.youngs_modulus, m.friction, m.tangential_damping};
  c.rolling = {m.youngs_modulus, m.rolling_limit};
  c.twist = {m.youngs_modulus, m.twisting_limit, m.friction};
  c.use_rolling = m.rolling;
  c.use_twisting = m.twisting;
  return c;
}

}  // namespace granheat
