#pragma once
// LaneVec3: a three-vector of plain doubles for the SIMD loops of the contact
// pass. Eigen's fixed-size Vector3d code uses SSE packets for two of the
// three components, which the compiler cannot widen across loop iterations;
// with this type the contact laws compile to straight scalar code that the
// loop vectorizer turns into one pair per SIMD lane. The contact laws are
// written once, generic over the vector type (this or Vec3), with the free
// functions below. Everything is always inlined: the kernels compiled for
// AVX2 / AVX-512 must not leave out-of-line copies the linker could pick
// for the generic code (SimdKernels.ShareNoInlineCode).
#include <cmath>

#include "granheat/core/types.hpp"

namespace granheat {

struct LaneVec3 {  // trivial (no initialisers): no memset in the SIMD loop
  Real x, y, z;
};

[[gnu::always_inline]] inline LaneVec3 operator+(const LaneVec3& a, const LaneVec3& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
[[gnu::always_inline]] inline LaneVec3 operator-(const LaneVec3& a, const LaneVec3& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
[[gnu::always_inline]] inline LaneVec3 operator-(const LaneVec3& a) { return {-a.x, -a.y, -a.z}; }
[[gnu::always_inline]] inline LaneVec3 operator*(Real s, const LaneVec3& a) { return {s * a.x, s * a.y, s * a.z}; }
[[gnu::always_inline]] inline LaneVec3 operator*(const LaneVec3& a, Real s) { return {a.x * s, a.y * s, a.z * s}; }
[[gnu::always_inline]] inline LaneVec3 operator/(const LaneVec3& a, Real s) { return {a.x / s, a.y / s, a.z / s}; }
[[gnu::always_inline]] inline LaneVec3& operator+=(LaneVec3& a, const LaneVec3& b) { return a = a + b; }
[[gnu::always_inline]] inline LaneVec3& operator-=(LaneVec3& a, const LaneVec3& b) { return a = a - b; }
[[gnu::always_inline]] inline LaneVec3& operator*=(LaneVec3& a, Real s) { return a = a * s; }

[[gnu::always_inline]] inline Real dot(const LaneVec3& a, const LaneVec3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
[[gnu::always_inline]] inline LaneVec3 cross(const LaneVec3& a, const LaneVec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
// c ? a : b component-wise (a blend in SIMD code, no branch).
[[gnu::always_inline]] inline LaneVec3 select(bool c, const LaneVec3& a, const LaneVec3& b) {
  return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z};
}

// The same free functions for Eigen's Vec3.
[[gnu::always_inline]] inline Real dot(const Vec3& a, const Vec3& b) { return a.dot(b); }
[[gnu::always_inline]] inline Vec3 cross(const Vec3& a, const Vec3& b) { return a.cross(b); }
[[gnu::always_inline]] inline Vec3 select(bool c, const Vec3& a, const Vec3& b) { return c ? a : b; }

}  // namespace granheat
