#pragma once
// LeesEdwardsCell: the triply periodic box with a Lees-Edwards shift across
// the y boundary. The only place that wraps positions; the image arithmetic
// is lees_edwards_image.hpp (images()).
//
// Convention (PHYSICS.md 2): flow along x, gradient along y, vorticity along z.
// The image of a grain one cell height above (k = +1) sits at
//   x + k (s, Ly, 0) and moves with v + k gamma_dot Ly e_x,
// with s = shear_offset in [0, Lx), advanced as ds/dt = gamma_dot Ly(t).
// The height Ly breathes to hold sigma_yy; grains follow affinely, so the
// relative velocity of a pair also carries the affine dilation rate
// (dLy/dt / Ly) r_y e_y, which includes the dLy/dt jump across the boundary.
#include <cmath>
#include <utility>

#include "granheat/cell/lees_edwards_image.hpp"
#include "granheat/core/types.hpp"

namespace granheat {

struct PairImage {
  Vec3 branch;      // r_c = x_j(nearest image) - x_i
  int image_y = 0;  // k: the image of j used is k cells above
};

class LeesEdwardsCell {
 public:
  LeesEdwardsCell() = default;
  LeesEdwardsCell(Vec3 lengths, Real shear_rate)
      : length_(std::move(lengths)), inverse_length_(length_.cwiseInverse()), shear_rate_(shear_rate) {}

  [[nodiscard]] const Vec3& lengths() const { return length_; }
  [[nodiscard]] const Vec3& inverse_lengths() const {
    return inverse_length_;
  }  // 1 / lengths(), as the images use them
  [[nodiscard]] Real volume() const { return length_.prod(); }
  [[nodiscard]] Real shear_offset() const { return shear_offset_; }
  [[nodiscard]] Real shear_rate() const { return shear_rate_; }
  [[nodiscard]] Real height_rate() const { return length_rate_.y(); }     // dLy/dt
  [[nodiscard]] const Vec3& length_rate() const { return length_rate_; }  // dL/dt per axis

  void set_shear_rate(Real gamma_dot) { shear_rate_ = gamma_dot; }
  void set_shear_offset(Real s) { shear_offset_ = wrap_periodic(s, length_.x()); }
  void set_height_rate(Real rate) { length_rate_ = Vec3(0.0, rate, 0.0); }
  // Rates of all three lengths (isotropic compression during preparation).
  void set_length_rate(const Vec3& rate) { length_rate_ = rate; }
  // New height; the caller moves the grains affinely (see dilate_y).
  void set_height(Real ly) {
    length_.y() = ly;
    inverse_length_.y() = 1.0 / ly;
  }
  void set_lengths(const Vec3& l) {
    length_ = l;
    inverse_length_ = l.cwiseInverse();
    shear_offset_ = wrap_periodic(shear_offset_, l.x());
  }

  // ds/dt = gamma_dot Ly(t), wrapped modulo Lx (PHYSICS.md 2, pitfalls).
  void advance_shear(Real dt) {
    shear_offset_ = wrap_periodic(shear_offset_ + shear_rate_ * length_.y() * dt, length_.x());
  }

  // Nearest Lees-Edwards image of x_j seen from x_i. Valid when the pair
  // distance is below half of every cell length (checked at setup).
  [[nodiscard]] PairImage nearest_image(const Vec3& xi, const Vec3& xj) const {
    PairImage p;
    Vec3 d = xj - xi;
    const Real k = images().to_nearest(d.x(), d.y(), d.z());
    p.branch = d;
    p.image_y = std::abs(k) < 1e9 ? static_cast<int>(k) : 0;  // k is NaN only for a blown-up grain
    return p;
  }

  // The numbers of the image arithmetic (the SIMD kernels and the neighbour
  // list copy them into locals before their loops).
  [[nodiscard]] LeesEdwardsImages images() const {
    return {length_.x(),         length_.y(),         length_.z(),  inverse_length_.x(),
            inverse_length_.y(), inverse_length_.z(), shear_offset_};
  }

  // Affine strain rate of each axis, dL/dt / L.
  [[nodiscard]] Vec3 strain_rate() const { return length_rate_.cwiseQuotient(length_); }
  // Velocity jump of the image one cell above: gamma_dot Ly.
  [[nodiscard]] Real image_velocity() const { return shear_rate_ * length_.y(); }

  // Velocity of j's image minus v_j, plus the affine dilation of the branch
  // (diag(dL/dt / L) r_c): add to (v_j - v_i) to get the relative velocity of
  // the pair centres.
  [[nodiscard]] Vec3 relative_velocity_offset(const PairImage& p) const {
    return relative_velocity_offset(p, strain_rate(), image_velocity());
  }
  // The same with strain_rate() and image_velocity() computed once per pass.
  [[nodiscard]] static Vec3 relative_velocity_offset(const PairImage& p, const Vec3& strain_rate, Real image_velocity) {
    Vec3 dv = strain_rate.cwiseProduct(p.branch);
    dv.x() += p.image_y * image_velocity;
    return dv;
  }

  // Mean shear flow gamma_dot (y - Ly/2) e_x: zero mean momentum, and the
  // reference for the kinetic stress v' = v - streaming velocity.
  [[nodiscard]] Real streaming_velocity(Real y) const { return shear_rate_ * (y - 0.5 * length_.y()); }
  // v' = v - streaming_velocity(x_y) e_x of a grain at x moving at v.
  [[nodiscard]] Vec3 peculiar_velocity(const Vec3& v, const Vec3& x) const {
    Vec3 peculiar = v;
    peculiar.x() -= streaming_velocity(x.y());
    return peculiar;
  }

  // Bring a grain back into [0, L) in every direction; crossing the y
  // boundary shifts x by the offset and v_x by the velocity jump.
  void wrap(Vec3& x, Vec3& v) const {
    if (x.y() >= length_.y() || x.y() < 0.0) {
      Real k = std::floor(x.y() / length_.y());
      Real y = x.y() - k * length_.y();
      // Round-off at the faces (y = -1e-18 gives k = -1 and y = Ly): a grain
      // on the top face is the bottom-face grain one image up, so it takes
      // one more crossing (the x and v_x shifts must match the y shift).
      if (y >= length_.y()) {
        y = 0.0;
        k += 1.0;
      } else if (y < 0.0) {
        y = 0.0;
      }
      x.y() = y;
      x.x() -= k * shear_offset_;
      v.x() -= k * shear_rate_ * length_.y();
    }
    x.x() = wrap_periodic(x.x(), length_.x());
    x.z() = wrap_periodic(x.z(), length_.z());
  }

  // granheat::nearest_integer (lees_edwards_image.hpp).
  static Real nearest_integer(Real v) { return granheat::nearest_integer(v); }

  static Real wrap_periodic(Real v, Real l) {
    if (v >= 0.0 && v < l) return v;  // the usual case: no division, no floor
    Real w = v - l * std::floor(v / l);
    if (w >= l) w -= l;  // v slightly negative rounds up to l
    return w;
  }

 private:
  Vec3 length_ = Vec3::Ones();
  Vec3 inverse_length_ = Vec3::Ones();  // 1 / length_, for the images
  Real shear_offset_ = 0.0;
  Real shear_rate_ = 0.0;
  Vec3 length_rate_ = Vec3::Zero();
};

}  // namespace granheat
