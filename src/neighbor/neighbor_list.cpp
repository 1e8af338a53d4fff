#include "granheat/neighbor/neighbor_list.hpp"

#include <limits>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "granheat/core/error.hpp"
#include "granheat/core/parallel.hpp"

namespace granheat {

namespace {

int cell_index(Real x, Real width, int n) {
  const Real f = std::floor(x / width);
  if (!(std::abs(f) < 1e9)) return 0;  // a non-finite position (blow-up, reported at the next measured step)
  int c = static_cast<int>(f);
  c %= n;
  if (c < 0) c += n;
  return c;
}

}  // namespace

void NeighborList::build(const Particles& p, const LeesEdwardsCell& cell, int threads) {
  const Vec3& L = cell.lengths();
  const Real r = radius();
  for (int a = 0; a < 3; ++a) {
    if (L[a] < 2.0 * r) {
      throw Error("cell length " + std::to_string(L[a]) + " along axis " + std::string(1, "xyz"[a]) +
                  " is below twice the neighbour radius " + std::to_string(r) +
                  ": use more grains (grains.count) or a smaller numerics.skin");
    }
  }
  std::array<int, 3> nc;
  Vec3 w;
  for (int a = 0; a < 3; ++a) {
    nc[a] = std::max(1, static_cast<int>(std::floor(L[a] / r)));
    w[a] = L[a] / nc[a];
  }
  const std::size_t ncells = static_cast<std::size_t>(nc[0]) * nc[1] * nc[2];
  auto flat = [&](int cx, int cy, int cz) { return (static_cast<std::size_t>(cz) * nc[1] + cy) * nc[0] + cx; };

  const std::size_t n = p.size();
  grain_cell_.resize(n);
  cell_start_.assign(ncells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = p.position[i];
    const std::size_t c =
        flat(cell_index(x.x(), w.x(), nc[0]), cell_index(x.y(), w.y(), nc[1]), cell_index(x.z(), w.z(), nc[2]));
    grain_cell_[i] = static_cast<int>(c);
    ++cell_start_[c + 1];
  }
  for (std::size_t c = 0; c < ncells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_grains_.resize(n);
  {
    // cell_start_[c] is the next free place of cell c while filling, then
    // the end of c, which is the start of c + 1: shifted back below.
    for (std::size_t i = 0; i < n; ++i)
      cell_grains_[static_cast<std::size_t>(cell_start_[static_cast<std::size_t>(grain_cell_[i])]++)] =
          static_cast<Index>(i);
    for (std::size_t c = ncells; c > 0; --c) cell_start_[c] = cell_start_[c - 1];
    cell_start_[0] = 0;
  }

  // Stencil of each cell: the cells that can hold a j within r of any point of
  // it, ascending and deduplicated (small cells counts wrap onto themselves),
  // stored as runs of consecutive cell indices, whose grains are contiguous
  // in cell_grains_. At most kMaxStencil cells: the cells are at least r
  // wide, so a shifted row spans at most 4 columns.
  stencil_.resize(ncells * 2 * kMaxStencil);
  stencil_runs_.resize(ncells);
  const Real s = cell.shear_offset();
  const int team = std::max(1, threads);
#pragma omp parallel for schedule(static) num_threads(team) if (team > 1)
  for (int cz = 0; cz < nc[2]; ++cz)
    for (int cy = 0; cy < nc[1]; ++cy)
      for (int cx = 0; cx < nc[0]; ++cx) {
        const std::size_t cell_at = flat(cx, cy, cz);
        std::array<int, kMaxStencil> st{};
        std::size_t count = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          const int ty = cy + dy;
          // j in row ty is seen through the image k: x_j + k s must lie in
          // [cx w - r, (cx+1) w + r].
          const int k = ty < 0 ? -1 : (ty >= nc[1] ? 1 : 0);
          const int wy = (ty % nc[1] + nc[1]) % nc[1];
          int x_lo, x_hi;
          if (k == 0) {
            x_lo = cx - 1;
            x_hi = cx + 1;
          } else {
            x_lo = static_cast<int>(std::floor((cx * w.x() - r - k * s) / w.x()));
            x_hi = static_cast<int>(std::floor(((cx + 1) * w.x() + r - k * s) / w.x()));
          }
          for (int tx = x_lo; tx <= x_hi; ++tx)
            for (int dz = -1; dz <= 1; ++dz) {
              const int wx = (tx % nc[0] + nc[0]) % nc[0];
              const int wz = ((cz + dz) % nc[2] + nc[2]) % nc[2];
              if (count == kMaxStencil) throw Error("neighbour list: a cell's stencil exceeds its bound");
              st[count++] = static_cast<int>(flat(wx, wy, wz));
            }
        }
        std::sort(st.begin(), st.begin() + static_cast<std::ptrdiff_t>(count));
        count = static_cast<std::size_t>(std::unique(st.begin(), st.begin() + static_cast<std::ptrdiff_t>(count)) -
                                         st.begin());
        int* runs = stencil_.data() + cell_at * 2 * kMaxStencil;
        std::size_t m = 0;
        for (std::size_t q = 0; q < count; ++q) {
          if (m > 0 && runs[2 * m - 1] + 1 == st[q]) {
            runs[2 * m - 1] = st[q];
          } else {
            runs[2 * m] = runs[2 * m + 1] = st[q];
            ++m;
          }
        }
        stencil_runs_[cell_at] = static_cast<std::uint8_t>(m);
      }

  // The pairs of grains [chunk_begin(k), chunk_begin(k + 1)) per chunk, on
  // the threads, concatenated in chunk order: the list does not depend on
  // the thread count. A candidate is written, and kept by advancing the
  // row's end only if it is a pair within reach (no branch on that test,
  // which goes either way).
  const auto chunks = static_cast<std::size_t>(team);
  chunk_first_.resize(chunks);
  chunk_second_.resize(chunks);
  const Vec3* x = p.position.data();
  const Real* d = p.diameter.data();
#pragma omp parallel for schedule(static) num_threads(team) if (team > 1)
  for (std::size_t k = 0; k < chunks; ++k) {
    std::vector<Index>& firsts = chunk_first_[k];
    std::vector<Index>& seconds = chunk_second_[k];
    firsts.clear();
    seconds.clear();
    for (std::size_t i = chunk_begin(n, chunks, k); i < chunk_begin(n, chunks, k + 1); ++i) {
      const auto ci = static_cast<std::size_t>(grain_cell_[i]);
      const int* runs = stencil_.data() + ci * 2 * kMaxStencil;
      const std::size_t nruns = stencil_runs_[ci];
      std::size_t candidates = 0;
      for (std::size_t q = 0; q < nruns; ++q)
        candidates += static_cast<std::size_t>(cell_start_[static_cast<std::size_t>(runs[2 * q + 1]) + 1] -
                                               cell_start_[static_cast<std::size_t>(runs[2 * q])]);
      const std::size_t row_begin = seconds.size();
      seconds.resize(row_begin + candidates);
      Index* row = seconds.data() + row_begin;
      std::size_t kept = 0;
      const auto self = static_cast<Index>(i);
      for (std::size_t q = 0; q < nruns; ++q) {
        const Index from = cell_start_[static_cast<std::size_t>(runs[2 * q])];
        const Index to = cell_start_[static_cast<std::size_t>(runs[2 * q + 1]) + 1];
        for (Index g = from; g < to; ++g) {
          const Index j = cell_grains_[static_cast<std::size_t>(g)];
          const auto uj = static_cast<std::size_t>(j);
          // The pair's own reach plus the skin (at most the cells' radius).
          const Real reach = 0.5 * (d[i] + d[uj]) + skin_;
          const bool near = cell.nearest_image(x[i], x[uj]).branch.squaredNorm() < reach * reach;
          row[kept] = j;
          kept += static_cast<std::size_t>(near & (j > self));
        }
      }
      std::sort(row, row + kept);
      seconds.resize(row_begin + kept);
      firsts.resize(seconds.size(), self);
    }
  }
  first_.clear();
  second_.clear();
  for (std::size_t k = 0; k < chunks; ++k) {
    first_.insert(first_.end(), chunk_first_[k].begin(), chunk_first_[k].end());
    second_.insert(second_.end(), chunk_second_[k].begin(), chunk_second_[k].end());
  }
  position_at_build_ = p.position;
  diameter_at_build_ = p.diameter;
  length_at_build_ = L;
  ++builds_;
}

Real NeighborList::max_growth(const Particles& p) const {
  if (diameter_at_build_.size() != p.size()) return std::numeric_limits<Real>::infinity();
  Real g = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) g = std::max(g, p.diameter[i] - diameter_at_build_[i]);
  return g;
}

DisplacementSinceBuild NeighborList::displacement_since_build(const LeesEdwardsCell& cell, Real total_shear) const {
  // Minus the affine shear and dilation of the build position. The affine
  // shear is that of the mean flow gamma_dot (y - Ly/2) e_x
  // (LeesEdwardsCell::streaming_velocity), zero at mid-height: measured from
  // y = 0 instead, every grain would carry a spurious uniform drift of half
  // the offset change and the list would be rebuilt Ly / (2 radius) times too
  // often.
  DisplacementSinceBuild d;
  d.cell_ = cell;
  d.x0_ = position_at_build_.data()->data();
  d.shear_ = total_shear - shear_at_build_;
  d.inverse_height_at_build_ = 1.0 / length_at_build_.y();
  const Vec3 strain = cell.lengths().cwiseQuotient(length_at_build_) - Vec3::Ones();
  d.strain_x_ = strain.x();
  d.strain_y_ = strain.y();
  d.strain_z_ = strain.z();
  return d;
}

bool NeighborList::exceeds_skin(Real max_displacement2, const LeesEdwardsCell& cell, Real total_shear,
                                Real growth) const {
  const Vec3& L = cell.lengths();
  const Real d_gamma = (total_shear - shear_at_build_) / L.y();
  const Vec3 d_eps = L.cwiseQuotient(length_at_build_) - Vec3::Ones();
  const Real affine = (std::abs(d_gamma) + d_eps.cwiseAbs().maxCoeff()) * radius();
  // Grains that grew by up to `growth` reach further by as much.
  return 2.0 * std::sqrt(max_displacement2) + affine + growth > skin_;
}

bool NeighborList::needs_rebuild(const Particles& p, const LeesEdwardsCell& cell, Real total_shear, Real growth,
                                 int threads) const {
  if (!built_for(p)) return true;
  // A local copy, so that its members stay in registers and the loop vectorizes.
  const DisplacementSinceBuild displacement = displacement_since_build(cell, total_shear);
  const Real* x = p.position.data()->data();
  Real max2 = 0.0;
  const std::size_t n = p.size();
  if (threads > 1) {
#pragma omp parallel for schedule(static) reduction(max : max2) num_threads(threads)
    for (std::size_t i = 0; i < n; ++i) max2 = std::max(max2, displacement.squared(i, x + 3 * i));
  } else {
    for (std::size_t i = 0; i < n; ++i) max2 = std::max(max2, displacement.squared(i, x + 3 * i));
  }
  return exceeds_skin(max2, cell, total_shear, growth);
}

}  // namespace granheat
