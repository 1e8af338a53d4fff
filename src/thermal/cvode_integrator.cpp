// CVODE (BDF, Newton, KLU) on the frozen conductance network. The state
// vector wraps ThermalState::theta without a copy; the Jacobian
// -C^-1 (L + h) is exact and constant over a call, so Newton converges in
// one iteration and CVODE's step is limited by accuracy only (stiff-safe).
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <string>

#include "granheat/core/error.hpp"
#include "granheat/thermal/thermal_integrator.hpp"

namespace granheat {

namespace {

void check(int flag, const char* what) {
  if (flag < 0) throw NumericalError(std::string("CVODE: ") + what + " failed with flag " + std::to_string(flag));
}

}  // namespace

struct CvodeThermalIntegrator::Impl {
  Real rtol, atol;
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
  Eigen::SparseMatrix<Real, Eigen::RowMajor, sunindextype> csr;

  ~Impl() {
    if (cvode) CVodeFree(&cvode);
    if (solver) SUNLinSolFree(solver);
    if (jacobian) SUNMatDestroy(jacobian);
    if (y) N_VDestroy(y);
    if (context) SUNContext_Free(&context);
  }

  static int rhs(realtype /*t*/, N_Vector yv, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    const ThermalState& s = *self->state;
    conduction_rates(s, *self->network, *self->positions, self->rate, N_VGetArrayPointer(yv));
    add_advection(s, *self->advection, self->rate);
    std::copy(self->rate.begin(), self->rate.end(), N_VGetArrayPointer(ydot));
    return 0;
  }

  static int jac(realtype, N_Vector, N_Vector, SUNMatrix j, void* user, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    const auto& a = self->csr;
    const sunindextype nnz = a.nonZeros();
    if (SM_NNZ_S(j) < nnz) return -1;
    std::copy(a.outerIndexPtr(), a.outerIndexPtr() + a.rows() + 1, SM_INDEXPTRS_S(j));
    std::copy(a.innerIndexPtr(), a.innerIndexPtr() + nnz, SM_INDEXVALS_S(j));
    std::copy(a.valuePtr(), a.valuePtr() + nnz, SM_DATA_S(j));
    return 0;
  }

  // J = -C^-1 (L + h), block diagonal over the fields; fixed grains: zero rows.
  void assemble_jacobian() {
    const ThermalState& s = *state;
    const std::size_t n = s.grains;
    std::vector<Eigen::Triplet<Real, sunindextype>> t;
    t.reserve(s.fields() * (4 * network->size() + n));
    std::vector<Real> diag(s.ambient_conductance);
    for (std::size_t c = 0; c < network->size(); ++c) {
      diag[network->first[c]] += network->conductance[c];
      diag[network->second[c]] += network->conductance[c];
    }
    for (std::size_t f = 0; f < s.fields(); ++f) {
      const auto off = static_cast<sunindextype>(f * n);
      for (std::size_t c = 0; c < network->size(); ++c) {
        const sunindextype i = network->first[c], j = network->second[c];
        const Real h = network->conductance[c];
        if (!s.fixed[i]) t.emplace_back(off + i, off + j, h / s.capacity[i]);
        if (!s.fixed[j]) t.emplace_back(off + j, off + i, h / s.capacity[j]);
      }
      for (std::size_t i = 0; i < n; ++i)
        t.emplace_back(off + static_cast<sunindextype>(i), off + static_cast<sunindextype>(i),
                       s.fixed[i] ? 0.0 : -diag[i] / s.capacity[i]);
    }
    csr.resize(size, size);
    csr.setFromTriplets(t.begin(), t.end());
    csr.makeCompressed();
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
    check(CVodeSetLinearSolver(cvode, solver, jacobian), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(cvode, jac), "CVodeSetJacFn");
  }
};

CvodeThermalIntegrator::CvodeThermalIntegrator(Real relative_tolerance, Real absolute_tolerance)
    : impl_(std::make_unique<Impl>()) {
  impl_->rtol = relative_tolerance;
  impl_->atol = absolute_tolerance;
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
  m.assemble_jacobian();
  m.ensure_linear_solver(m.csr.nonZeros());
  check(CVodeReInit(m.cvode, 0.0, m.y), "CVodeReInit");
  check(CVodeSetStopTime(m.cvode, dt), "CVodeSetStopTime");
  realtype t = 0.0;
  const int flag = CVode(m.cvode, dt, m.y, &t, CV_NORMAL);
  check(flag, "CVode");
  long steps = 0, rhs = 0, jacs = 0;
  CVodeGetNumSteps(m.cvode, &steps);
  CVodeGetNumRhsEvals(m.cvode, &rhs);
  CVodeGetNumJacEvals(m.cvode, &jacs);
  ++stats_.calls;
  stats_.steps += steps;
  stats_.rhs_evaluations += rhs;
  stats_.jacobian_evaluations += jacs;
}

}  // namespace granheat
