// The contact laws compiled for the baseline instruction set of the build (contact_laws_body.hpp).
#define GRANHEAT_SIMD_NAMESPACE simd_generic
#include "contact_laws_body.hpp"
