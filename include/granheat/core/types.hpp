#pragma once
// Basic numeric types shared by every module.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cstdint>

namespace granheat {

using Real = double;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Index = std::int32_t;

// A std::vector<Vec3> is then 3 N contiguous Reals (the hot loops read it so).
static_assert(sizeof(Vec3) == 3 * sizeof(Real));

}  // namespace granheat
