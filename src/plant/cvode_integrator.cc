#include "quadtune/plant/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <stdexcept>
#include <string>

namespace quadtune {

std::string sundials_version() { return SUNDIALS_VERSION; }
namespace {

void check(int flag, const char* call) {
  if (flag < 0) throw std::runtime_error(std::string("CVODE: ") + call + " failed with flag " + std::to_string(flag));
}
template <typename P>
P* check_ptr(P* p, const char* call) {
  if (p == nullptr) throw std::runtime_error(std::string("CVODE: ") + call + " returned null");
  return p;
}

}  // namespace

struct CvodeIntegrator::Impl {
  PlantModel model;
  PlantInput<double> input;
  SUNContext context = nullptr;
  N_Vector y = nullptr;
  SUNMatrix jacobian = nullptr;
  SUNLinearSolver linear_solver = nullptr;
  SUNNonlinearSolver nonlinear_solver = nullptr;
  void* cvode = nullptr;
  IntegratorStats totals;  // CVodeReInit resets CVODE's counters at every tick: keep running sums

  std::string last_error;  // CVODE's own message for its last failure
  static void on_error(int, const char*, const char* function, char* message, void* user_data) {
    static_cast<Impl*>(user_data)->last_error = std::string(function) + ": " + message;
  }

  static int rhs(sunrealtype, N_Vector y, N_Vector ydot, void* user_data) {
    const auto* self = static_cast<const Impl*>(user_data);
    const Eigen::Map<const PlantState<double>> x(N_VGetArrayPointer(y));
    Eigen::Map<PlantState<double>> dx(N_VGetArrayPointer(ydot));
    dx = plant_derivative<double>(self->model, PlantState<double>(x), self->input);
    return dx.allFinite() ? 0 : 1;  // a positive return asks CVODE to retry with a smaller step
  }

  ~Impl() {
    if (cvode != nullptr) CVodeFree(&cvode);
    if (nonlinear_solver != nullptr) SUNNonlinSolFree(nonlinear_solver);
    if (linear_solver != nullptr) SUNLinSolFree(linear_solver);
    if (jacobian != nullptr) SUNMatDestroy(jacobian);
    if (y != nullptr) N_VDestroy(y);
    if (context != nullptr) SUNContext_Free(&context);  // last: after every object created in it (docs/plant.md §4)
  }
};

CvodeIntegrator::CvodeIntegrator(const PlantModel& model, const IntegratorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.model = model;
  check(SUNContext_Create(nullptr, &s.context), "SUNContext_Create");
  s.y = check_ptr(N_VNew_Serial(kStateSize, s.context), "N_VNew_Serial");
  N_VConst(0.0, s.y);
  NV_Ith_S(s.y, state_index::q) = 1.0;
  const bool adams = options.cvode_multistep == CvodeMultistep::adams;
  s.cvode = check_ptr(CVodeCreate(adams ? CV_ADAMS : CV_BDF, s.context), "CVodeCreate");
  check(CVodeInit(s.cvode, &Impl::rhs, 0.0, s.y), "CVodeInit");
  check(CVodeSetUserData(s.cvode, &s), "CVodeSetUserData");
  check(CVodeSetErrHandlerFn(s.cvode, &Impl::on_error, &s), "CVodeSetErrHandlerFn");  // kept, not printed
  check(CVodeSStolerances(s.cvode, options.cvode_rtol, options.cvode_atol), "CVodeSStolerances");
  check(CVodeSetMaxNumSteps(s.cvode, options.cvode_max_steps_per_tick), "CVodeSetMaxNumSteps");  // default cap: 500 (docs/plant.md §4)
  if (adams) {
    s.nonlinear_solver = check_ptr(SUNNonlinSol_FixedPoint(s.y, 0, s.context), "SUNNonlinSol_FixedPoint");
    check(CVodeSetNonlinearSolver(s.cvode, s.nonlinear_solver), "CVodeSetNonlinearSolver");
  } else {
    s.jacobian = check_ptr(SUNDenseMatrix(kStateSize, kStateSize, s.context), "SUNDenseMatrix");
    s.linear_solver = check_ptr(SUNLinSol_Dense(s.y, s.jacobian, s.context), "SUNLinSol_Dense");
    check(CVodeSetLinearSolver(s.cvode, s.linear_solver, s.jacobian), "CVodeSetLinearSolver");
  }
}

CvodeIntegrator::~CvodeIntegrator() = default;

void CvodeIntegrator::advance(PlantState<double>& x, const PlantInput<double>& u, double t0, double dt) {
  Impl& s = *impl_;
  s.input = u;
  apply_held_command(s.model, x, u);
  Eigen::Map<PlantState<double>>(N_VGetArrayPointer(s.y)) = x;
  const double t1 = t0 + dt;
  check(CVodeReInit(s.cvode, t0, s.y), "CVodeReInit");
  check(CVodeSetStopTime(s.cvode, t1), "CVodeSetStopTime");
  check(CVodeSetInitStep(s.cvode, dt), "CVodeSetInitStep");  // skips the start-up steps (docs/plant.md §4)
  sunrealtype t_reached = t0;
  s.last_error.clear();
  if (const int flag = CVode(s.cvode, t1, s.y, &t_reached, CV_NORMAL); flag < 0)
    throw IntegratorFailure("CVODE failed with flag " + std::to_string(flag) + " between t = " + std::to_string(t0) +
                            " and " + std::to_string(t1) + " s" + (s.last_error.empty() ? "" : " (" + s.last_error + ")"));
  long steps = 0, rhs = 0;
  check(CVodeGetNumSteps(s.cvode, &steps), "CVodeGetNumSteps");
  check(CVodeGetNumRhsEvals(s.cvode, &rhs), "CVodeGetNumRhsEvals");
  s.totals.steps += steps;
  s.totals.rhs_evaluations += rhs;
  x = Eigen::Map<const PlantState<double>>(N_VGetArrayPointer(s.y));
  renormalize_attitude(x);
}

IntegratorStats CvodeIntegrator::stats() const { return impl_->totals; }

void CvodeIntegrator::set_motor_efficiency(const Eigen::Vector4d& eta) { impl_->model.motor_efficiency = eta; }

}  // namespace quadtune
