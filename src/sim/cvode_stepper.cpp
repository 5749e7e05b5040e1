// CVODE set-up, the two callbacks (right-hand side and analytic Jacobian) and
// the per-tick restart. Every SUNDIALS object is owned by a unique_ptr with a
// deleter that calls its SUNDIALS destructor, declared in creation order so
// destruction runs in reverse (CVODE memory before the solver objects it
// points at, the context last).
#include "sim/cvode_stepper.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <type_traits>
#include <utility>

#include "sim/sundials_compat.hpp"

namespace kneectl {
namespace {

using real = sundials_compat::real;
static_assert(std::is_same_v<real, double>, "kneectl's CVODE stepper needs SUNDIALS built for double");

constexpr sunindextype state_size = 4;
static_assert(PlantState<double>::RowsAtCompileTime == state_size);

struct ContextDeleter {
  void operator()(SUNContext ctx) const noexcept { SUNContext_Free(&ctx); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const noexcept { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const noexcept { SUNMatDestroy(m); }
};
struct LinearSolverDeleter {
  void operator()(SUNLinearSolver ls) const noexcept { static_cast<void>(SUNLinSolFree(ls)); }
};
struct CvodeMemDeleter {
  void operator()(void* mem) const noexcept { CVodeFree(&mem); }
};
// CVodeGetReturnFlagName returns a malloc'd string the caller must free.
struct CFreeDeleter {
  void operator()(char* s) const noexcept { std::free(s); }
};

using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinearSolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;
using CvodeMemPtr = std::unique_ptr<void, CvodeMemDeleter>;

std::string flag_name(int flag) {
  const std::unique_ptr<char, CFreeDeleter> name(CVodeGetReturnFlagName(static_cast<long>(flag)));
  return name ? std::string(name.get()) : std::string("flag ") + std::to_string(flag);
}

std::string format_seconds(double t_s) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.10g", t_s);
  return std::string(buf.data());
}

[[noreturn]] void throw_flag(const char* call, int flag) {
  throw CvodeError(std::string("CVODE set-up failed: ") + call + " returned " + flag_name(flag));
}

void check_flag(const char* call, int flag) {
  if (flag < 0) throw_flag(call, flag);
}

}  // namespace

struct CvodeStepper::Impl {
  // The message buffer holds CVODE's last error text; filled from inside
  // CVode() by the error handler, so it must not allocate.
  static constexpr std::size_t message_capacity = 320;

  double rtol = 0.0;
  double atol = 0.0;
  std::optional<long> max_steps;

  ContextPtr ctx;
  VectorPtr y;
  MatrixPtr jac_matrix;
  LinearSolverPtr linear_solver;
  CvodeMemPtr mem;

  // What the callbacks see during one advance().
  const KneePlant<double>* plant = nullptr;
  PlantInput<double> input{};

  double t_s = 0.0;
  CvodeStats stats{};

  bool failed = false;
  int fail_flag = 0;               // CVODE return flag, or 0 for a kneectl-side refusal
  const char* fail_reason = nullptr;  // kneectl-side refusal (literal)
  double fail_t_reached_s = 0.0;
  double fail_from_s = 0.0;
  double fail_to_s = 0.0;
  std::array<char, message_capacity> cvode_message{};
  std::size_t cvode_message_length = 0;

  void clear_message() noexcept {
    cvode_message_length = 0;
    cvode_message[0] = '\0';
  }
  // Appends without allocating or formatting; newlines become spaces so the
  // report stays on one line.
  void append_message(const char* text) noexcept {
    if (text == nullptr) return;
    for (const char* p = text; *p != '\0' && cvode_message_length + 1 < message_capacity; ++p) {
      const char c = (*p == '\n' || *p == '\r') ? ' ' : *p;
      cvode_message[cvode_message_length++] = c;
    }
    cvode_message[cvode_message_length] = '\0';
  }

  void accumulate_stats() noexcept {
    long n = 0;
    if (CVodeGetNumSteps(mem.get(), &n) == CV_SUCCESS) stats.steps += n;
    if (CVodeGetNumRhsEvals(mem.get(), &n) == CV_SUCCESS) stats.rhs_evals += n;
    if (CVodeGetNumJacEvals(mem.get(), &n) == CVLS_SUCCESS) stats.jac_evals += n;
    if (CVodeGetNumLinSolvSetups(mem.get(), &n) == CV_SUCCESS) stats.linear_setups += n;
    if (CVodeGetNumErrTestFails(mem.get(), &n) == CV_SUCCESS) stats.error_test_failures += n;
    if (CVodeGetNumNonlinSolvIters(mem.get(), &n) == CV_SUCCESS) stats.nonlinear_iterations += n;
    if (CVodeGetNumNonlinSolvConvFails(mem.get(), &n) == CV_SUCCESS) stats.nonlinear_conv_failures += n;
  }

  static int plant_rhs(real /*t*/, N_Vector y, N_Vector ydot, void* user_data) noexcept {
    const auto* impl = static_cast<const Impl*>(user_data);
    const Eigen::Map<const PlantState<double>> x(N_VGetArrayPointer(y));
    Eigen::Map<PlantState<double>> dx(N_VGetArrayPointer(ydot));
    if (impl->plant == nullptr) {  // the priming solve at construction: dx/dt = 0
      dx.setZero();
      return 0;
    }
    dx = impl->plant->derivative(x, impl->input);
    // A positive return is "recoverable": CVODE retries with a smaller step.
    return dx.allFinite() ? 0 : 1;
  }

  static int plant_jacobian(real /*t*/, N_Vector y, N_Vector /*fy*/, SUNMatrix jac, void* user_data, N_Vector /*tmp1*/,
                     N_Vector /*tmp2*/, N_Vector /*tmp3*/) noexcept {
    const auto* impl = static_cast<const Impl*>(user_data);
    const Eigen::Map<const PlantState<double>> x(N_VGetArrayPointer(y));
    // SUNDenseMatrix stores its M×N entries column-major, as Eigen does.
    Eigen::Map<PlantJacobian<double>> j(SUNDenseMatrix_Data(jac));
    if (impl->plant == nullptr) {  // the priming solve at construction
      j.setZero();
      return 0;
    }
    j = impl->plant->jacobian(x, impl->input);
    return j.allFinite() ? 0 : 1;
  }

#if SUNDIALS_VERSION_MAJOR >= 7
  static void record_error(int /*line*/, const char* func, const char* /*file*/, const char* msg, SUNErrCode /*code*/,
                    void* user_data, SUNContext /*ctx*/) noexcept {
    auto* impl = static_cast<Impl*>(user_data);
    impl->clear_message();
    impl->append_message(func);
    impl->append_message(": ");
    impl->append_message(msg);
  }
#else
  static void record_error(int error_code, const char* /*module*/, const char* function, char* msg, void* user_data) noexcept {
    if (error_code >= 0) return;  // CV_WARNING (e.g. "t + h = t"): not a failure, and not printed either
    auto* impl = static_cast<Impl*>(user_data);
    impl->clear_message();
    impl->append_message(function);
    impl->append_message(": ");
    impl->append_message(msg);
  }
#endif

  bool fail(int flag, const char* reason, double from_s, double to_s) noexcept {
    failed = true;
    fail_flag = flag;
    fail_reason = reason;
    fail_from_s = from_s;
    fail_to_s = to_s;
    real t_cur = from_s;
    if (flag != 0 && mem && CVodeGetCurrentTime(mem.get(), &t_cur) != CV_SUCCESS) t_cur = from_s;
    fail_t_reached_s = t_cur;
    return false;
  }
};

CvodeStepper::CvodeStepper(double rtol, double atol, std::optional<long> max_steps) : impl_(std::make_unique<Impl>()) {
  if (!(std::isfinite(rtol) && rtol >= 0.0))
    throw CvodeError("CVODE set-up failed: rtol must be a finite number >= 0, got " + format_seconds(rtol));
  if (!(std::isfinite(atol) && atol >= 0.0))
    throw CvodeError("CVODE set-up failed: atol must be a finite number >= 0, got " + format_seconds(atol));
  if (rtol == 0.0 && atol == 0.0)
    throw CvodeError("CVODE set-up failed: rtol and atol cannot both be 0 (no error weight would be finite)");
  if (max_steps && *max_steps < 1)
    throw CvodeError("CVODE set-up failed: max_steps must be >= 1, got " + std::to_string(*max_steps));
  Impl& s = *impl_;
  s.rtol = rtol;
  s.atol = atol;
  s.max_steps = max_steps;
  s.clear_message();

  SUNContext raw_ctx = nullptr;
  if (sundials_compat::create_context(&raw_ctx) != 0 || raw_ctx == nullptr)
    throw CvodeError("CVODE set-up failed: SUNContext_Create");
  s.ctx.reset(raw_ctx);

#if SUNDIALS_VERSION_MAJOR >= 7
  // Route errors into our buffer: replacing the default handler
  // (SUNLogErrHandlerFn, which prints through the SUNLogger) keeps CVODE's
  // failures off stderr. CVODE 7 sends warnings straight to the SUNLogger,
  // so a logging-enabled SUNDIALS 7 build may still print those.
  check_flag("SUNContext_ClearErrHandlers", SUNContext_ClearErrHandlers(s.ctx.get()));
  check_flag("SUNContext_PushErrHandler", SUNContext_PushErrHandler(s.ctx.get(), Impl::record_error, impl_.get()));
#endif

  s.y.reset(N_VNew_Serial(state_size, s.ctx.get()));
  if (!s.y) throw CvodeError("CVODE set-up failed: N_VNew_Serial");
  N_VConst(0.0, s.y.get());

  s.mem.reset(CVodeCreate(CV_BDF, s.ctx.get()));
  if (!s.mem) throw CvodeError("CVODE set-up failed: CVodeCreate");
#if SUNDIALS_VERSION_MAJOR < 7
  check_flag("CVodeSetErrHandlerFn", CVodeSetErrHandlerFn(s.mem.get(), Impl::record_error, impl_.get()));
#endif
  check_flag("CVodeInit", CVodeInit(s.mem.get(), Impl::plant_rhs, 0.0, s.y.get()));
  check_flag("CVodeSetUserData", CVodeSetUserData(s.mem.get(), impl_.get()));

  s.jac_matrix.reset(SUNDenseMatrix(state_size, state_size, s.ctx.get()));
  if (!s.jac_matrix) throw CvodeError("CVODE set-up failed: SUNDenseMatrix");
  s.linear_solver.reset(SUNLinSol_Dense(s.y.get(), s.jac_matrix.get(), s.ctx.get()));
  if (!s.linear_solver) throw CvodeError("CVODE set-up failed: SUNLinSol_Dense");
  check_flag("CVodeSetLinearSolver", CVodeSetLinearSolver(s.mem.get(), s.linear_solver.get(), s.jac_matrix.get()));
  check_flag("CVodeSetJacFn", CVodeSetJacFn(s.mem.get(), Impl::plant_jacobian));

  // Priming solve: CVODE's first CVode() call allocates the linear solver's
  // saved Jacobian (cvLsInitialize clones the matrix once). Doing it here, on
  // dx/dt = 0 from y = 1 with benign tolerances, keeps every allocation at
  // configuration time, so advance() never allocates
  // (tests/cvode/cvode_no_alloc.cpp). CVodeReInit in advance() discards this
  // history; the statistics never include it. The caller's tolerances and
  // step budget are set afterwards, so absurd ones fail in advance(), where
  // CVODE judges them, not here.
  constexpr double priming_tolerance = 1e-6;
  check_flag("CVodeSStolerances", CVodeSStolerances(s.mem.get(), priming_tolerance, priming_tolerance));
  N_VConst(1.0, s.y.get());
  check_flag("CVodeReInit", CVodeReInit(s.mem.get(), 0.0, s.y.get()));
  constexpr double priming_span_s = 1e-3;
  check_flag("CVodeSetStopTime", CVodeSetStopTime(s.mem.get(), priming_span_s));
  real t_reached = 0.0;
  check_flag("CVode (priming solve)", CVode(s.mem.get(), priming_span_s, s.y.get(), &t_reached, CV_NORMAL));
  s.clear_message();

  check_flag("CVodeSStolerances", CVodeSStolerances(s.mem.get(), rtol, atol));
  if (max_steps) check_flag("CVodeSetMaxNumSteps", CVodeSetMaxNumSteps(s.mem.get(), *max_steps));
}

CvodeStepper::~CvodeStepper() = default;
CvodeStepper::CvodeStepper(CvodeStepper&&) noexcept = default;
CvodeStepper& CvodeStepper::operator=(CvodeStepper&&) noexcept = default;

bool CvodeStepper::advance(const KneePlant<double>& plant, PlantState<double>& x, const PlantInput<double>& u,
                           double dt_s) noexcept {
  if (!impl_) return false;  // moved-from
  Impl& s = *impl_;
  if (s.failed) return false;
  const double t0 = s.t_s;
  const double t1 = t0 + dt_s;
  if (!(std::isfinite(dt_s) && dt_s > 0.0 && t1 > t0)) return s.fail(0, "dt_s must be a finite number > 0", t0, t1);
  if (!x.allFinite()) return s.fail(0, "the state entering the step is not finite", t0, t1);

  s.plant = &plant;
  s.input = u;
  Eigen::Map<PlantState<double>> y(N_VGetArrayPointer(s.y.get()));
  y = x;

  // The inputs jump at the tick: restart the multistep history (order 1,
  // fresh step-size estimate) and stop exactly at the next tick.
  s.clear_message();
  int flag = CVodeReInit(s.mem.get(), t0, s.y.get());
  if (flag < 0) return s.fail(flag, nullptr, t0, t1);
  ++s.stats.reinits;
  flag = CVodeSetStopTime(s.mem.get(), t1);
  if (flag < 0) return s.fail(flag, nullptr, t0, t1);

  real t_reached = t0;
  flag = CVode(s.mem.get(), t1, s.y.get(), &t_reached, CV_NORMAL);
  s.accumulate_stats();
  if (flag < 0) return s.fail(flag, nullptr, t0, t1);
  if (!y.allFinite()) return s.fail(0, "CVODE returned a non-finite state", t0, t1);

  x = y;
  s.t_s = t1;
  return true;
}

void CvodeStepper::reset() noexcept {
  if (!impl_) return;
  Impl& s = *impl_;
  s.t_s = 0.0;
  s.stats = CvodeStats{};
  s.failed = false;
  s.fail_flag = 0;
  s.fail_reason = nullptr;
  s.clear_message();
}

const CvodeStats& CvodeStepper::stats() const noexcept {
  static const CvodeStats empty{};
  return impl_ ? impl_->stats : empty;
}

bool CvodeStepper::failed() const noexcept { return impl_ && impl_->failed; }

double CvodeStepper::time_s() const noexcept { return impl_ ? impl_->t_s : 0.0; }

double CvodeStepper::rtol() const noexcept { return impl_ ? impl_->rtol : 0.0; }

double CvodeStepper::atol() const noexcept { return impl_ ? impl_->atol : 0.0; }

std::string CvodeStepper::error_message() const {
  if (!impl_ || !impl_->failed) return {};
  const Impl& s = *impl_;
  std::string line = "CVODE failed ";
  if (s.fail_flag != 0) {
    line += "with " + flag_name(s.fail_flag) + " at t = " + format_seconds(s.fail_t_reached_s) + " s";
  } else {
    line += "at t = " + format_seconds(s.fail_from_s) + " s";
  }
  line += " (advancing " + format_seconds(s.fail_from_s) + " -> " + format_seconds(s.fail_to_s) + " s";
  line += ", rtol " + format_seconds(s.rtol) + ", atol " + format_seconds(s.atol);
  if (s.max_steps) line += ", max_steps " + std::to_string(*s.max_steps);
  line += ")";
  if (s.fail_reason != nullptr) {
    line += ": ";
    line += s.fail_reason;
  } else if (s.cvode_message_length > 0) {
    line += ": ";
    line += s.cvode_message.data();
  }
  return line;
}

}  // namespace kneectl
