#pragma once
// The blow-up check of a measured step: a NumericalError naming the step,
// the grain(s) and the likely cause for a non-finite position, velocity or
// force; an overlap beyond max(0.2, 10 dn*/d) of the pair diameter (dn*: the
// Hertz overlap at the target stress); mechanical energy growing by more
// than half of the energy turnover without work (measure/energy_budget.hpp);
// with the thermal model, a non-finite temperature, heat capacity, source
// or ambient conductance of a grain, or a non-finite measured mean
// temperature or heat flux.
#include <string>

#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/measure/measurement.hpp"
#include "granheat/state/particles.hpp"
#include "granheat/thermal/thermal_state.hpp"

namespace granheat {

class BlowUpCheck {
 public:
  BlowUpCheck() = default;
  explicit BlowUpCheck(Real overlap_alarm) : overlap_alarm_(overlap_alarm) {}

  struct Step {
    long steps = 0;
    Real time = 0.0;
    bool compression = false;   // no energy check while the cell is compressed
    bool sizes_change = false;  // thermal expansion: only the finiteness is checked
    Real max_overlap_ratio = 0.0;
    Index overlap_i = 0, overlap_j = 0;
  };
  // Throws NumericalError when the measured state m has blown up; thermal:
  // the temperatures, null without the thermal model.
  void check(const Measurement& m, const Particles& p, const LeesEdwardsCell& cell, const Step& step,
             const ThermalState* thermal = nullptr);
  // The energy check starts again from the next measured step.
  void reset_baseline() { has_baseline_ = false; }
  [[nodiscard]] Real overlap_alarm() const { return overlap_alarm_; }

 private:
  static void check_thermal(const Measurement& m, const ThermalState& s, const Particles& p, const std::string& at);
  Real overlap_alarm_ = 0.2;   // largest overlap / d_ij of a sane run
  bool has_baseline_ = false;  // KE + EE - W + Q at the first measured step
  Real baseline_ = 0.0;
};

}  // namespace granheat
