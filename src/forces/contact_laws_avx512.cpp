// The contact laws compiled for AVX-512 F/DQ/VL/BW (CMakeLists.txt sets the flags) (contact_laws_body.hpp).
#define GRANHEAT_SIMD_NAMESPACE simd_avx512
#include "contact_laws_body.hpp"
