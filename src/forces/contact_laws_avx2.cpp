// The contact laws compiled for AVX2 (CMakeLists.txt sets the flags) (contact_laws_body.hpp).
#define GRANHEAT_SIMD_NAMESPACE simd_avx2
#include "contact_laws_body.hpp"
