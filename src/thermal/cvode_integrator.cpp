// CVODE (BDF, Newton) on the frozen conductance network. The state vector
// wraps ThermalState::theta without a copy. The Jacobian J = -C^-1 (L + h)
// (L the network's Laplacian, h the ambient conductances) is exact and
// constant over a call, so CVODE's step is limited by accuracy only
// (stiff-safe). Newton's linear systems (I - gamma J) x = b are solved by
//   gmres: SPGMR, matrix-free (J v from the network, O(contacts) per
//          product) with the diagonal of I - gamma J as preconditioner:
//          no factorisation, memory and work linear in the grains;
//   klu:   KLU on the assembled sparse matrix, exact, but its fill-in on a
//          3D contact network grows faster than the grains (docs/bench.md).
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <algorithm>
#include <string>

#include "granheat/core/error.hpp"
#include "granheat/core/headroom.hpp"
#include "granheat/core/stop_flag.hpp"
#include "granheat/thermal/thermal_integrator.hpp"

namespace granheat {

namespace {

void check(int flag, const char* what) {
  if (flag < 0) throw NumericalError(std::string("CVODE: ") + what + " failed with flag " + std::to_string(flag));
}

// A sparse matrix in compressed rows, in buffers that keep their size.
struct Csr {
  std::vector<sunindextype> row_start, column;
  std::vector<Real> value;
};

// Each of the n rows of `a` sorted by column (a few entries: insertion) and
// its repeated columns summed in their order, the rows compacted in place.
void sort_and_merge_rows(Csr& a, std::size_t n) {
  std::vector<sunindextype>& start = a.row_start;
  sunindextype out = 0, begin = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const sunindextype end = start[i + 1];
    for (sunindextype k = begin + 1; k < end; ++k) {
      const sunindextype column = a.column[k];
      const Real value = a.value[k];
      sunindextype m = k;
      for (; m > begin && a.column[m - 1] > column; --m) {
        a.column[m] = a.column[m - 1];
        a.value[m] = a.value[m - 1];
      }
      a.column[m] = column;
      a.value[m] = value;
    }
    start[i] = out;
    for (sunindextype k = begin; k < end; ++k) {
      if (out > start[i] && a.column[out - 1] == a.column[k]) {
        a.value[out - 1] += a.value[k];
      } else {
        a.column[out] = a.column[k];
        a.value[out] = a.value[k];
        ++out;
      }
    }
    begin = end;
  }
  start[n] = out;
}

// `copies` copies of the n x n matrix `block` along the diagonal of `to`.
void tile_diagonal(const Csr& block, std::size_t n, std::size_t copies, Csr& to) {
  const auto nnz = static_cast<std::size_t>(block.row_start[n]);
  resize_with_headroom(to.row_start, copies * n + 1);
  resize_with_headroom(to.column, copies * nnz);
  resize_with_headroom(to.value, copies * nnz);
  for (std::size_t f = 0; f < copies; ++f) {
    const auto row_offset = static_cast<sunindextype>(f * nnz), column_offset = static_cast<sunindextype>(f * n);
    for (std::size_t i = 0; i < n; ++i) to.row_start[f * n + i] = row_offset + block.row_start[i];
    for (std::size_t k = 0; k < nnz; ++k) {
      to.column[f * nnz + k] = column_offset + block.column[k];
      to.value[f * nnz + k] = block.value[k];
    }
  }
  to.row_start[copies * n] = static_cast<sunindextype>(copies * nnz);
}

}  // namespace

struct CvodeThermalIntegrator::Impl {
  Real rtol, atol;
  CvodeLinearSolver kind = CvodeLinearSolver::Gmres;
  SUNContext context = nullptr;
  void* cvode = nullptr;
  N_Vector y = nullptr;
  SUNMatrix jacobian = nullptr;
  SUNLinearSolver solver = nullptr;
  sunindextype size = 0, capacity = 0;
  // Data of the current call, read by the callbacks.
  ThermalState* state = nullptr;
  const ThermalNetwork* network = nullptr;
  const std::vector<Vec3>* positions = nullptr;
  const std::vector<Vec3>* advection = nullptr;
  std::vector<Real> rate;
  // gmres: (sum_c H_c + h_i) / C_i per grain (0 for a fixed grain), so that
  // J v = -C^-1 (L + h) v and the preconditioner 1 + gamma diag need no
  // matrix; klu: the sums sum_c H_c + h_i of the assembly.
  std::vector<Real> diagonal;
  // klu: J in CSR (rows and columns f * N + i), assembled into buffers that
  // keep their size (Eigen's setFromTriplets allocates at every call).
  Csr csr, block;                    // block: one field's (J is block diagonal, the blocks equal)
  std::vector<sunindextype> cursor;  // the assembly's next place per row

  ~Impl() {
    if (cvode) CVodeFree(&cvode);
    if (solver) SUNLinSolFree(solver);
    if (jacobian) SUNMatDestroy(jacobian);
    if (y) N_VDestroy(y);
    if (context) SUNContext_Free(&context);
  }

  static int rhs(realtype /*t*/, N_Vector yv, N_Vector ydot, void* user) {
    if (stop_signalled()) return -1;  // CVode returns; advance() throws Interrupted
    auto* self = static_cast<Impl*>(user);
    const ThermalState& s = *self->state;
    conduction_rates(s, *self->network, *self->positions, self->rate, N_VGetArrayPointer(yv));
    add_advection(s, *self->advection, self->rate);
    std::copy(self->rate.begin(), self->rate.end(), N_VGetArrayPointer(ydot));
    return 0;
  }

  static int jac(realtype, N_Vector, N_Vector, SUNMatrix j, void* user, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    const Csr& a = self->csr;
    const auto nnz = static_cast<sunindextype>(a.column.size());
    if (SM_NNZ_S(j) < nnz || SM_ROWS_S(j) + 1 != static_cast<sunindextype>(a.row_start.size())) return -1;
    std::copy(a.row_start.begin(), a.row_start.end(), SM_INDEXPTRS_S(j));
    std::copy(a.column.begin(), a.column.end(), SM_INDEXVALS_S(j));
    std::copy(a.value.begin(), a.value.end(), SM_DATA_S(j));
    return 0;
  }

  // Jv = J v, field by field (J is block diagonal over the fields).
  static int jacobian_times(N_Vector v, N_Vector jv, realtype, N_Vector, N_Vector, void* user, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    const ThermalState& s = *self->state;
    const ThermalNetwork& net = *self->network;
    const std::size_t n = s.grains;
    const Real* in = N_VGetArrayPointer(v);
    Real* out = N_VGetArrayPointer(jv);
    for (std::size_t f = 0; f < s.fields(); ++f) {
      const Real* x = in + f * n;
      Real* y = out + f * n;
      // -(L + h) x / C = (sum_c H_c (x_j - x_i) - h_i x_i) / C_i: the
      // exchange terms first, then the diagonal's part from `diagonal`.
      std::fill(y, y + n, 0.0);
      for (std::size_t c = 0; c < net.size(); ++c) {
        const Index i = net.first[c], j = net.second[c];
        const Real h = net.conductance[c];
        y[i] += h * x[j];
        y[j] += h * x[i];
      }
      for (std::size_t i = 0; i < n; ++i) y[i] = s.fixed[i] ? 0.0 : y[i] / s.capacity[i] - self->diagonal[i] * x[i];
    }
    return 0;
  }

  // z = P^-1 r with P = diag(I - gamma J) = 1 + gamma diagonal.
  static int precondition(realtype, N_Vector, N_Vector, N_Vector r, N_Vector z, realtype gamma, realtype, int,
                          void* user) {
    auto* self = static_cast<Impl*>(user);
    const std::size_t n = self->state->grains;
    const Real* in = N_VGetArrayPointer(r);
    Real* out = N_VGetArrayPointer(z);
    for (std::size_t f = 0; f < self->state->fields(); ++f)
      for (std::size_t i = 0; i < n; ++i) out[f * n + i] = in[f * n + i] / (1.0 + gamma * self->diagonal[i]);
    return 0;
  }

  // The diagonal of -J per grain: (sum_c H_c + h_i) / C_i; 0 for fixed grains.
  void compute_diagonal() {
    const ThermalState& s = *state;
    static_cast<void>(explicit_stable_step(s, *network, diagonal));  // the sums sum_c H_c + h_i
    for (std::size_t i = 0; i < s.grains; ++i) diagonal[i] = s.fixed[i] ? 0.0 : diagonal[i] / s.capacity[i];
  }

  // J = -C^-1 (L + h), block diagonal over the fields; fixed grains: zero
  // rows (their diagonal entry kept, 0). Each row's columns in increasing
  // order, the entries of two contacts between the same grains summed.
  void assemble_jacobian() {
    const ThermalState& s = *state;
    const ThermalNetwork& net = *network;
    const std::size_t n = s.grains, fields = s.fields();
    static_cast<void>(explicit_stable_step(s, net, diagonal));  // the sums sum_c H_c + h_i
    // One field's block: counts per row, their prefix sums, then the entries.
    std::vector<sunindextype>& start = block.row_start;
    resize_with_headroom(start, n + 1);
    std::fill(start.begin(), start.end(), 0);
    for (std::size_t c = 0; c < net.size(); ++c) {
      if (!s.fixed[net.first[c]]) ++start[static_cast<std::size_t>(net.first[c]) + 1];
      if (!s.fixed[net.second[c]]) ++start[static_cast<std::size_t>(net.second[c]) + 1];
    }
    for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i] + 1;  // + the diagonal
    resize_with_headroom(block.column, static_cast<std::size_t>(start[n]));
    resize_with_headroom(block.value, static_cast<std::size_t>(start[n]));
    resize_with_headroom(cursor, n);
    std::copy(start.begin(), start.end() - 1, cursor.begin());
    auto put = [&](std::size_t row, sunindextype column, Real value) {
      const auto at = static_cast<std::size_t>(cursor[row]++);
      block.column[at] = column;
      block.value[at] = value;
    };
    for (std::size_t i = 0; i < n; ++i)
      put(i, static_cast<sunindextype>(i), s.fixed[i] ? 0.0 : -diagonal[i] / s.capacity[i]);
    for (std::size_t c = 0; c < net.size(); ++c) {
      const Index i = net.first[c], j = net.second[c];
      const Real h = net.conductance[c];
      if (!s.fixed[i]) put(static_cast<std::size_t>(i), j, h / s.capacity[i]);
      if (!s.fixed[j]) put(static_cast<std::size_t>(j), i, h / s.capacity[j]);
    }
    sort_and_merge_rows(block, n);
    tile_diagonal(block, n, fields, csr);  // the fields' blocks along the diagonal
  }

  void ensure(ThermalState& s) {
    const auto n = static_cast<sunindextype>(s.theta.size());
    if (cvode && n == size) {
      N_VSetArrayPointer(s.theta.data(), y);
      return;
    }
    if (cvode) throw NumericalError("CVODE thermal integrator: the number of unknowns changed");
    size = n;
    check(SUNContext_Create(nullptr, &context), "SUNContext_Create");
    y = N_VMake_Serial(n, s.theta.data(), context);
    cvode = CVodeCreate(CV_BDF, context);
    if (!cvode || !y) throw NumericalError("CVODE: allocation failed");
    check(CVodeInit(cvode, rhs, 0.0, y), "CVodeInit");
    check(CVodeSStolerances(cvode, rtol, atol), "CVodeSStolerances");
    check(CVodeSetUserData(cvode, this), "CVodeSetUserData");
    check(CVodeSetMaxNumSteps(cvode, 100000), "CVodeSetMaxNumSteps");
  }

  // Krylov dimension of SPGMR and its restarts, enough for the stiff cases
  // of the tests and the benchmark (calls up to 1e4 explicit bounds long).
  // The linear tolerance is that factor times the Newton tolerance
  // (CVODE's default 0.05 conserved heat only to ~rtol in the tests; 1e-3
  // to a tenth of it, at about the same cost in the stiff benchmark).
  static constexpr int kKrylovDimension = 30;
  static constexpr int kRestarts = 5;
  static constexpr Real kLinearTolerance = 1e-3;

  void ensure_gmres() {
    if (solver) return;
    solver = SUNLinSol_SPGMR(y, SUN_PREC_LEFT, kKrylovDimension, context);
    if (!solver) throw NumericalError("CVODE: SPGMR allocation failed");
    check(SUNLinSol_SPGMRSetMaxRestarts(solver, kRestarts), "SUNLinSol_SPGMRSetMaxRestarts");
    check(CVodeSetLinearSolver(cvode, solver, nullptr), "CVodeSetLinearSolver");
    check(CVodeSetJacTimes(cvode, nullptr, jacobian_times), "CVodeSetJacTimes");
    check(CVodeSetPreconditioner(cvode, nullptr, precondition), "CVodeSetPreconditioner");
    check(CVodeSetEpsLin(cvode, kLinearTolerance), "CVodeSetEpsLin");
  }

  void ensure_linear_solver(sunindextype nnz) {
    if (solver && nnz <= capacity) {
      check(SUNLinSol_KLUReInit(solver, jacobian, capacity, SUNKLU_REINIT_PARTIAL), "SUNLinSol_KLUReInit");
      return;
    }
    if (solver) SUNLinSolFree(solver);
    if (jacobian) SUNMatDestroy(jacobian);
    capacity = std::max<sunindextype>(nnz + nnz / 4, size);
    jacobian = SUNSparseMatrix(size, size, capacity, CSR_MAT, context);
    solver = SUNLinSol_KLU(y, jacobian, context);
    if (!jacobian || !solver) throw NumericalError("CVODE: KLU allocation failed");
    // AMD (0), for the symmetric pattern: much less fill-in than KLU's
    // default COLAMD (docs/bench.md, "What the code's choices rest on").
    check(SUNLinSol_KLUSetOrdering(solver, 0), "SUNLinSol_KLUSetOrdering");
    check(CVodeSetLinearSolver(cvode, solver, jacobian), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(cvode, jac), "CVodeSetJacFn");
  }
};

CvodeThermalIntegrator::CvodeThermalIntegrator(Real relative_tolerance, Real absolute_tolerance,
                                               CvodeLinearSolver linear_solver)
    : impl_(std::make_unique<Impl>()) {
  impl_->rtol = relative_tolerance;
  impl_->atol = absolute_tolerance;
  impl_->kind = linear_solver;
}

CvodeThermalIntegrator::~CvodeThermalIntegrator() = default;

void CvodeThermalIntegrator::advance(ThermalState& s, const ThermalNetwork& net, const std::vector<Vec3>& x,
                                     const std::vector<Vec3>& advection, Real dt) {
  Impl& m = *impl_;
  m.state = &s;
  m.network = &net;
  m.positions = &x;
  m.advection = &advection;
  m.ensure(s);
  if (m.kind == CvodeLinearSolver::Gmres) {
    m.compute_diagonal();
    m.ensure_gmres();
  } else {
    m.assemble_jacobian();
    m.ensure_linear_solver(static_cast<sunindextype>(m.csr.column.size()));
  }
  check(CVodeReInit(m.cvode, 0.0, m.y), "CVodeReInit");
  check(CVodeSetStopTime(m.cvode, dt), "CVodeSetStopTime");
  realtype t = 0.0;
  const int flag = CVode(m.cvode, dt, m.y, &t, CV_NORMAL);
  if (flag < 0) throw_if_stop_signalled("during a CVODE thermal solve");
  check(flag, "CVode");
  long steps = 0, rhs = 0, jacs = 0, setups = 0, products = 0;
  CVodeGetNumSteps(m.cvode, &steps);
  CVodeGetNumRhsEvals(m.cvode, &rhs);
  CVodeGetNumJacEvals(m.cvode, &jacs);
  CVodeGetNumLinSolvSetups(m.cvode, &setups);
  CVodeGetNumJtimesEvals(m.cvode, &products);
  ++stats_.calls;
  stats_.steps += steps;
  stats_.rhs_evaluations += rhs;
  stats_.jacobian_evaluations += jacs;
  stats_.linear_setups += setups;
  stats_.jacobian_products += products;
}

}  // namespace granheat
