// Steady state of the frozen conductance network (PHYSICS.md 4c), solved
// exactly, cluster by cluster.
//
// The free grains split into connected clusters (conducting contacts between
// free grains). A cluster is anchored when one of its grains exchanges heat
// with the ambient or touches a fixed-temperature grain: its block of
// L + h is then symmetric positive definite and the steady field is unique.
// A floating cluster (isolated grain, rattler pair, or the whole packing
// without ambient) has the constant mode as null space: its steady field is
// defined up to a constant, fixed here by its heat sum_i C_i theta_i, which
// the ODE conserves. If the cluster receives a net power S (sources), there
// is no steady state; the long-time limit of the ODE over dt is then taken:
// the mean temperature rises by S dt / sum C and the fluctuation is the
// steady one of the uniformly heated cluster, L phi = b - C S / sum C. Each
// floating cluster is pinned at one grain (a Dirichlet row holding that
// grain's current theta, so an isolated grain is left exactly as it was),
// and the whole system is one SPD matrix factorised once and reused by
// every field.
// The heat capacities do not enter the steady field itself, so widely
// different capacities (stiff networks) cost nothing here.
#include <Eigen/SparseCholesky>
#include <cmath>
#include <numeric>
#include <vector>

#include "granheat/core/error.hpp"
#include "granheat/thermal/thermal_integrator.hpp"

namespace granheat {

namespace {

// Union-find over grain indices (path halving, union by size).
struct Clusters {
  std::vector<Index> parent, size;
  explicit Clusters(std::size_t n) : parent(n), size(n, 1) { std::iota(parent.begin(), parent.end(), Index{0}); }
  Index root(Index i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void unite(Index a, Index b) {
    a = root(a);
    b = root(b);
    if (a == b) return;
    if (size[a] < size[b]) std::swap(a, b);
    parent[b] = a;
    size[a] += size[b];
  }
};

}  // namespace

void SteadyThermalSolver::advance(ThermalState& s, const ThermalNetwork& net, const std::vector<Vec3>& x,
                                  const std::vector<Vec3>& /*advection: not part of the network's steady state*/,
                                  Real dt) {
  const std::size_t n = s.grains;
  if (n == 0) return;

  // Clusters of free grains and which of them are anchored.
  Clusters clusters(n);
  for (std::size_t c = 0; c < net.size(); ++c) {
    const Index i = net.first[c], j = net.second[c];
    if (net.conductance[c] > 0.0 && !s.fixed[i] && !s.fixed[j]) clusters.unite(i, j);
  }
  std::vector<Index> root(n);
  for (std::size_t i = 0; i < n; ++i) root[i] = clusters.root(static_cast<Index>(i));
  std::vector<char> anchored(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (!s.fixed[i] && s.ambient_conductance[i] > 0.0) anchored[root[i]] = 1;
  for (std::size_t c = 0; c < net.size(); ++c) {
    const Index i = net.first[c], j = net.second[c];
    if (net.conductance[c] <= 0.0) continue;
    if (s.fixed[i] && !s.fixed[j]) anchored[root[j]] = 1;
    if (s.fixed[j] && !s.fixed[i]) anchored[root[i]] = 1;
  }
  // Floating clusters: pinned at their root grain; total capacity and power.
  std::vector<char> dirichlet(n, 0);  // fixed grains and pins
  std::vector<Real> cluster_capacity(n, 0.0), cluster_power(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (s.fixed[i]) {
      dirichlet[i] = 1;
      continue;
    }
    if (anchored[root[i]]) continue;
    cluster_capacity[root[i]] += s.capacity[i];
    cluster_power[root[i]] += s.source[i];
    if (root[i] == static_cast<Index>(i)) dirichlet[i] = 1;
  }
  auto floating = [&](std::size_t i) { return !s.fixed[i] && !anchored[root[i]]; };

  // L + h on the unknown grains, identity on the Dirichlet rows.
  std::vector<Real> diag(s.ambient_conductance);
  std::vector<Eigen::Triplet<Real>> entries;
  entries.reserve(2 * net.size() + n);
  for (std::size_t c = 0; c < net.size(); ++c) {
    const Index i = net.first[c], j = net.second[c];
    const Real h = net.conductance[c];
    diag[i] += h;
    diag[j] += h;
    if (!dirichlet[i] && !dirichlet[j]) {
      entries.emplace_back(i, j, -h);
      entries.emplace_back(j, i, -h);
    }
  }
  for (std::size_t i = 0; i < n; ++i) entries.emplace_back(i, i, dirichlet[i] ? 1.0 : diag[i]);
  Eigen::SparseMatrix<Real> a(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  a.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<Real>> solver(a);
  if (solver.info() != Eigen::Success) throw NumericalError("steady thermal solve: factorisation failed");

  Eigen::VectorXd b(n), theta(n);
  std::vector<Real> shift(n);
  for (std::size_t f = 0; f < s.fields(); ++f) {
    Real* th = s.field(f);
    const Vec3& g = s.gradient[f];
    // Right-hand side: G . r_c flows, fixed and pinned neighbours, sources,
    // ambient, and the uniform heating of floating clusters.
    b.setZero();
    for (std::size_t c = 0; c < net.size(); ++c) {
      const Index i = net.first[c], j = net.second[c];
      const Real h = net.conductance[c];
      const Real flow = h * g.dot(net.branch[c]);  // into i
      b[i] += flow;
      b[j] -= flow;
      if (dirichlet[j]) b[i] += h * th[j];  // fixed grains and pins
      if (dirichlet[i]) b[j] += h * th[i];
    }
    for (std::size_t i = 0; i < n; ++i) {
      Real& bi = b[static_cast<Eigen::Index>(i)];
      if (dirichlet[i]) {
        bi = th[i];
        continue;
      }
      bi += s.source[i] + s.ambient_conductance[i] * (s.ambient_temperature - g.dot(x[i]));
      if (floating(i)) bi -= s.capacity[i] * cluster_power[root[i]] / cluster_capacity[root[i]];
    }
    theta = solver.solve(b);
    // One step of iterative refinement against the assembled system.
    theta += solver.solve(b - a * theta);
    stats_.steps += 2;
    if (!theta.allFinite()) throw NumericalError("steady thermal solve: non-finite solution");
    // Floating clusters: shift each by a constant that restores its heat
    // plus the power injected over dt.
    std::fill(shift.begin(), shift.end(), 0.0);
    for (std::size_t i = 0; i < n; ++i)
      if (floating(i)) shift[root[i]] += s.capacity[i] * (th[i] - theta[static_cast<Eigen::Index>(i)]);
    for (std::size_t i = 0; i < n; ++i) {
      if (s.fixed[i]) continue;
      Real t = theta[static_cast<Eigen::Index>(i)];
      if (floating(i)) {
        const Index r = root[i];
        t += (shift[r] + cluster_power[r] * dt) / cluster_capacity[r];
      }
      th[i] = t;
    }
  }
  ++stats_.calls;
}

}  // namespace granheat
