#pragma once

namespace granheat {

// What the cell does during a step.
enum class SimulationPhase {
  Static,       // fixed cell, no shear (tests, frozen packings)
  Compression,  // isotropic affine compression towards the target pressure
  Relaxation,   // Ly holds sigma_yy, no shear
  Shear,        // Ly holds sigma_yy, Lees-Edwards shear at gamma_dot
};

}  // namespace granheat
