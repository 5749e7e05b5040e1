// The schema: one row per config key (path, field, unit, default, range,
// description), the rows src/config/config_loader.cpp reads a scenario with and
// config_reference.cpp prints as docs/config.md. Ranges that are the core's
// limits are written with the core's constants (kStimulatorHardLimit_mA,
// kMaxHandoverWindow_s), so a limit is stated once.
#include <limits>
#include <span>
#include <string_view>

#include "config/config_loader.hpp"

namespace kneectl {

namespace schema {
namespace {

// ---- the schema --------------------------------------------------------------------
// One row per key: key path, field, unit, default (or required / condition),
// range in the key's unit, description. Sections are the proper prefixes of
// the paths. Rules between keys (saturation > threshold current, whole ticks
// at the rate, ...) are not here: the core's validate() methods and
// Loader::build() check them and name the key.

// RK4 substeps beyond this only add round-off (and unbounded run time).
constexpr double kMaxSubsteps = 1'000'000;
// simulation.cvode.max_steps: CVODE's internal-step budget per tick (a C long).
constexpr double kMaxCvodeSteps = 1'000'000'000;
// "absent: none" of a slew limit or an integral clamp.
constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr Option kIntegrators[] = {{"rk4", Integrator::rk4}, {"cvode", Integrator::cvode},
                                   {"rk4-adaptive", Integrator::rk4_adaptive}};
constexpr Option kTransfers[] = {{"hold", TransferPolicy::hold}, {"reset", TransferPolicy::reset}};
constexpr Option kFatigueSources[] = {{"observer", FatigueSource::observer}, {"plant", FatigueSource::plant},
                                      {"estimator", FatigueSource::estimator}};
constexpr Option kReferenceTypes[] = {
    {"ramp_hold", ReferenceType::ramp_hold}, {"ramp", ReferenceType::ramp}, {"sine", ReferenceType::sine},
    {"table", ReferenceType::table}};
constexpr Option kAntiWindups[] = {{"none", AntiWindup::none},
                                   {"conditional_integration", AntiWindup::conditional_integration},
                                   {"back_calculation", AntiWindup::back_calculation}};
constexpr Option kHandoverTypes[] = {{"instant", HandoverType::instant}, {"blend", HandoverType::blend}};
constexpr Option kDerivativeOns[] = {{"error", DerivativeOn::error}, {"measurement", DerivativeOn::measurement}};
constexpr Option kStimulatorFaultPolicies[] = {{"motor_takes_over", StimulatorFaultPolicy::motor_takes_over},
                                              {"all_off", StimulatorFaultPolicy::all_off}};
constexpr Option kSchedulerTypes[] = {{"pdt", SchedulerType::pdt},
                                      {"fes_only", SchedulerType::fes_only},
                                      {"motor_only", SchedulerType::robot_only, "robot_only"},
                                      {"hysteresis", SchedulerType::hysteresis},
                                      {"open_loop", SchedulerType::open_loop}};

bool ramp_hold_or_ramp(const Scenario& s) {
  const ReferenceType t = s.loop.controller.reference.type;
  return t == ReferenceType::ramp_hold || t == ReferenceType::ramp;
}
bool ramp_hold(const Scenario& s) { return s.loop.controller.reference.type == ReferenceType::ramp_hold; }
bool ramp(const Scenario& s) { return s.loop.controller.reference.type == ReferenceType::ramp; }
bool sine(const Scenario& s) { return s.loop.controller.reference.type == ReferenceType::sine; }
bool table(const Scenario& s) { return s.loop.controller.reference.type == ReferenceType::table; }
bool pdt(const Scenario& s) { return s.loop.controller.scheduler.type == SchedulerType::pdt; }
bool hysteresis(const Scenario& s) { return s.loop.controller.scheduler.type == SchedulerType::hysteresis; }
bool pdt_or_hysteresis(const Scenario& s) { return pdt(s) || hysteresis(s); }
bool open_loop(const Scenario& s) { return s.loop.controller.scheduler.type == SchedulerType::open_loop; }

constexpr std::string_view kRampHoldOrRamp = "controller.reference.type is ramp_hold or ramp";
constexpr std::string_view kRampHold = "controller.reference.type is ramp_hold";
constexpr std::string_view kRamp = "controller.reference.type is ramp";
constexpr std::string_view kSine = "controller.reference.type is sine";
constexpr std::string_view kTable = "controller.reference.type is table";
constexpr std::string_view kPdt = "controller.scheduler.type is pdt";
constexpr std::string_view kHysteresis = "controller.scheduler.type is hysteresis";
constexpr std::string_view kPdtOrHysteresis = "controller.scheduler.type is pdt or hysteresis";
constexpr std::string_view kOpenLoop = "controller.scheduler.type is open_loop";

// clang-format off
const Key kSchema[] = {
  // key path                                         field                                                unit           default / required                              range                      description
  number("plant.shank.mass_kg",                       KNEECTL_FIELD(loop.plant.shank.mass_kg),             "kg",          required(),                                     gt(0),                     "shank and foot mass"),
  number("plant.shank.com_distance_m",                KNEECTL_FIELD(loop.plant.shank.com_distance_m),      "m",           required(),                                     any(),                     "knee axis to the centre of mass, l_c"),
  number("plant.shank.inertia_kgm2",                  KNEECTL_FIELD(loop.plant.shank.inertia_kgm2),        "kg m^2",      required(),                                     gt(0),                     "moment of inertia about the knee axis (not the centre of mass)"),
  number("plant.shank.gravity_mps2",                  KNEECTL_FIELD(loop.plant.shank.gravity_mps2),        "m/s^2",       required(),                                     any(),                     "gravitational acceleration g"),
  number("plant.shank.theta_eq_rad",                  KNEECTL_FIELD(loop.plant.shank.theta_eq_rad),        "rad",         required(),                                     any(),                     "offset of theta from the hanging shank (spec 9.3)"),
  number("plant.passive.phi0_rad",                    KNEECTL_FIELD(loop.plant.passive.phi0_rad),          "rad",         required(),                                     any(),                     "passive rest flexion (eq 2)"),
  number("plant.passive.d1",                          KNEECTL_FIELD(loop.plant.passive.d1),                "N m/rad",     required(),                                     any(),                     "passive stiffness (eq 2)"),
  number("plant.passive.d2",                          KNEECTL_FIELD(loop.plant.passive.d2),                "N m s/rad",   required(),                                     any(),                     "passive damping (eq 2)"),
  number("plant.passive.d3",                          KNEECTL_FIELD(loop.plant.passive.d3),                "N m",         required(),                                     any(),                     "flexion end stop gain (eq 2)"),
  number("plant.passive.d4",                          KNEECTL_FIELD(loop.plant.passive.d4),                "1/rad",       required(),                                     any(),                     "flexion end stop rate (eq 2)"),
  number("plant.passive.d5",                          KNEECTL_FIELD(loop.plant.passive.d5),                "N m",         required(),                                     any(),                     "extension end stop gain (eq 2)"),
  number("plant.passive.d6",                          KNEECTL_FIELD(loop.plant.passive.d6),                "1/rad",       required(),                                     any(),                     "extension end stop rate (eq 2)"),
  number("plant.muscle.c0",                           KNEECTL_FIELD(loop.plant.muscle.c0),                 "N m",         required(),                                     any(),                     "torque-angle curve, constant term (eq 3)"),
  number("plant.muscle.c1",                           KNEECTL_FIELD(loop.plant.muscle.c1),                 "N m/rad",     required(),                                     any(),                     "torque-angle curve, linear term (eq 3)"),
  number("plant.muscle.c2",                           KNEECTL_FIELD(loop.plant.muscle.c2),                 "N m/rad^2",   required(),                                     any(),                     "torque-angle curve, quadratic term (eq 3)"),
  number("plant.muscle.c3",                           KNEECTL_FIELD(loop.plant.muscle.c3),                 "s/rad",       required(),                                     any(),                     "force-velocity factor (eq 3)"),
  number("plant.muscle.activation_tau_s",             KNEECTL_FIELD(loop.plant.muscle.dynamics.activation_tau_s), "s",    required(),                                     gt(0),                     "activation time constant T_a (eq 6)"),
  number("plant.muscle.fatigue_tau_s",                KNEECTL_FIELD(loop.plant.muscle.dynamics.fatigue_tau_s), "s",       required(),                                     gt(0),                     "fatigue time constant T_f (eq 5)"),
  number("plant.muscle.recovery_tau_s",               KNEECTL_FIELD(loop.plant.muscle.dynamics.recovery_tau_s), "s",      required(),                                     gt(0),                     "recovery time constant T_r (eq 5)"),
  number("plant.muscle.mu_min",                       KNEECTL_FIELD(loop.plant.muscle.dynamics.mu_min),    "",            required(),                                     open(0, 1),                "least fatigue factor mu_min (eq 5)"),
  number("plant.stimulator.threshold_current_mA",     KNEECTL_FIELD(plant_stimulator.threshold_current_mA), "mA", required(),                                   ge(0),                     "threshold current I_t (eq 4)"),
  number("plant.stimulator.saturation_current_mA",    KNEECTL_FIELD(plant_stimulator.saturation_current_mA), "mA", required(),                                  any(),                     "saturation current I_s (eq 4); must be > threshold_current_mA"),
  number("initial_state.theta_rad",                   KNEECTL_FIELD(initial.theta_rad),                    "rad",         fallback(0.0),                                  any(),                     "knee angle at t = 0"),
  number("initial_state.omega_rad_s",                 KNEECTL_FIELD(initial.omega_rad_s),                  "rad/s",       fallback(0.0),                                  any(),                     "knee angular velocity at t = 0"),
  number("initial_state.activation",                  KNEECTL_FIELD(initial.activation),                   "",            fallback(0.0),                                  closed(0, 1),              "muscle activation at t = 0"),
  number("initial_state.fatigue",                     KNEECTL_FIELD(initial.fatigue),                      "",            fallback(1.0),                                  closed(0, 1),              "fatigue factor mu at t = 0 (1 = fresh)"),
  number("simulation.duration_s",                     KNEECTL_FIELD(duration_s),                           "s",           required(),                                     gt(0),                     "run length; a whole number of ticks at rate_hz"),
  number("simulation.rate_hz",                        KNEECTL_FIELD(rate_hz),                              "Hz",          required(),                                     closed(20, 10000),      "controller rate; one CSV row per tick; at least 20 Hz: a slower tick lets one command carry the knee across its range before the next check"),
  choice("simulation.integrator",                     KNEECTL_FIELD(integrator),                           kIntegrators,  fallback("rk4"),                                                           "plant integrator (spec 6)"),
  count ("simulation.substeps",                       KNEECTL_FIELD(loop.substeps),                                       fallback(10),                                   closed(1, kMaxSubsteps),   "RK4 steps per tick; also the fatigue observer's"),
  number("simulation.cvode.rtol",                     KNEECTL_FIELD(cvode_rtol),                           "",            fallback(1e-10),                                gt(0),                     "CVODE relative tolerance"),
  number("simulation.cvode.atol",                     KNEECTL_FIELD(cvode_atol),                           "",            fallback(1e-12),                                gt(0),                     "CVODE absolute tolerance"),
  count ("simulation.cvode.max_steps",                KNEECTL_FIELD(cvode_max_steps),                                     off(),                                          closed(1, kMaxCvodeSteps), "CVODE internal steps per tick; absent: CVODE's own limit (500)"),
  choice("controller.transfer",                       KNEECTL_FIELD(loop.controller.transfer),             kTransfers,    fallback("hold"),                                                          "integrator of the incoming loop at a switch (spec 4 step 4)"),
  choice("controller.fatigue_source",                 KNEECTL_FIELD(loop.fatigue_source),                  kFatigueSources, fallback("observer"),                                                    "fatigue the scheduler reads: the controller's estimate or the simulated plant's"),
  choice("controller.reference.type",                 KNEECTL_FIELD(loop.controller.reference.type),       kReferenceTypes, required(),                                                              "knee angle reference (spec 4)"),
  angle ("controller.reference.target_deg",           KNEECTL_FIELD(loop.controller.reference.target_rad), "deg",         required_if(ramp_hold_or_ramp, kRampHoldOrRamp, 0), any(),                 "final angle of ramp_hold; cap of ramp"),
  number("controller.reference.ramp_s",               KNEECTL_FIELD(loop.controller.reference.ramp_s),     "s",           required_if(ramp_hold, kRampHold, 0),           ge(0),                     "ramp_hold: time to reach target_deg"),
  angle ("controller.reference.slope_deg_s",          KNEECTL_FIELD(loop.controller.reference.slope_rad_s), "deg/s",      required_if(ramp, kRamp, 0),                    any(),                     "ramp: slope"),
  angle ("controller.reference.offset_deg",           KNEECTL_FIELD(loop.controller.reference.offset_rad), "deg",         required_if(sine, kSine, 0),                    any(),                     "sine: mean angle"),
  angle ("controller.reference.amplitude_deg",        KNEECTL_FIELD(loop.controller.reference.amplitude_rad), "deg",      required_if(sine, kSine, 0),                    any(),                     "sine: amplitude"),
  number("controller.reference.frequency_hz",         KNEECTL_FIELD(loop.controller.reference.frequency_hz), "Hz",        required_if(sine, kSine, 0),                    ge(0),                     "sine: frequency"),
  text  ("controller.reference.table_file",           KNEECTL_FIELD(reference_table_file),                                required_if(table, kTable, 0),                                             "table: CSV of t_s,angle_deg points (path relative to the file; times whole ticks, increasing; at most 1024), linear in between"),
  number("controller.motor_pid.kp",                   KNEECTL_FIELD(loop.controller.motor_pid.gains.kp),   "N m/rad",     required(),                                     any(),                     "motor PID proportional gain"),
  number("controller.motor_pid.ki",                   KNEECTL_FIELD(loop.controller.motor_pid.gains.ki),   "N m/(rad s)", required(),                                     any(),                     "motor PID integral gain"),
  number("controller.motor_pid.kd",                   KNEECTL_FIELD(loop.controller.motor_pid.gains.kd),   "N m s/rad",   required(),                                     any(),                     "motor PID derivative gain"),
  choice("controller.motor_pid.anti_windup",          KNEECTL_FIELD(loop.controller.motor_pid.anti_windup), kAntiWindups, fallback("none"),                                                          "motor PID: integrator protection when the output is limited (docs/pid.md)"),
  number("controller.motor_pid.tracking_time_constant_s", KNEECTL_FIELD(loop.controller.motor_pid.tracking_time_constant_s), "s", fallback(0.0),                     ge(0),                     "motor PID: back-calculation T_t; 0: sqrt(kd/ki), else kp/ki (docs/pid.md)"),
  number("controller.motor_pid.integral_min",         KNEECTL_FIELD(loop.controller.motor_pid.integral_min),                  "N m",  off(-kInf),                                     le(0),                     "motor PID: lower clamp of the integral term ki*I, output units; absent: none"),
  number("controller.motor_pid.integral_max",         KNEECTL_FIELD(loop.controller.motor_pid.integral_max),                  "N m",  off(kInf),                                      ge(0),                     "motor PID: upper clamp of the integral term ki*I, output units; absent: none"),
  number("controller.motor_pid.derivative_filter_tau_s", KNEECTL_FIELD(loop.controller.motor_pid.derivative_filter_tau_s), "s", fallback(0.0),                       ge(0),                     "motor PID: first-order filter on the D input; 0: off"),
  choice("controller.motor_pid.derivative_on",        KNEECTL_FIELD(loop.controller.motor_pid.derivative_on), kDerivativeOns, fallback("error"),                                                    "motor PID: D on the error (paper) or on the measurement (no reference kick)"),
  number("controller.fes_pid.kp",                     KNEECTL_FIELD(loop.controller.fes_pid.gains.kp),     "1/rad",       required(),                                     any(),                     "FES PID proportional gain (output u in [0, 1])"),
  number("controller.fes_pid.ki",                     KNEECTL_FIELD(loop.controller.fes_pid.gains.ki),     "1/(rad s)",   required(),                                     any(),                     "FES PID integral gain"),
  number("controller.fes_pid.kd",                     KNEECTL_FIELD(loop.controller.fes_pid.gains.kd),     "s/rad",       required(),                                     any(),                     "FES PID derivative gain"),
  choice("controller.fes_pid.anti_windup",          KNEECTL_FIELD(loop.controller.fes_pid.anti_windup), kAntiWindups, fallback("none"),                                                          "FES (u) PID: integrator protection when the output is limited (docs/pid.md)"),
  number("controller.fes_pid.tracking_time_constant_s", KNEECTL_FIELD(loop.controller.fes_pid.tracking_time_constant_s), "s", fallback(0.0),                     ge(0),                     "FES (u) PID: back-calculation T_t; 0: sqrt(kd/ki), else kp/ki (docs/pid.md)"),
  number("controller.fes_pid.integral_min",         KNEECTL_FIELD(loop.controller.fes_pid.integral_min),                  "",  off(-kInf),                                     le(0),                     "FES (u) PID: lower clamp of the integral term ki*I, output units; absent: none"),
  number("controller.fes_pid.integral_max",         KNEECTL_FIELD(loop.controller.fes_pid.integral_max),                  "",  off(kInf),                                      ge(0),                     "FES (u) PID: upper clamp of the integral term ki*I, output units; absent: none"),
  number("controller.fes_pid.derivative_filter_tau_s", KNEECTL_FIELD(loop.controller.fes_pid.derivative_filter_tau_s), "s", fallback(0.0),                       ge(0),                     "FES (u) PID: first-order filter on the D input; 0: off"),
  choice("controller.fes_pid.derivative_on",        KNEECTL_FIELD(loop.controller.fes_pid.derivative_on), kDerivativeOns, fallback("error"),                                                    "FES (u) PID: D on the error (paper) or on the measurement (no reference kick)"),
  choice("controller.scheduler.type",                 KNEECTL_FIELD(loop.controller.scheduler.type),       kSchedulerTypes, required(),                                                              "pdt (paper eq 12), FES only (Fig. 7), motor only, a fatigue/recovery threshold pair with hysteresis, or open_loop (a table's currents and torques, no loop; docs/identification.md)"),
  number("controller.scheduler.dwell_s",              KNEECTL_FIELD(scheduler_dwell_s),                    "s",           required_if(pdt, kPdt, 10),                     ge(0),                     "dwell tau, FES forced; a whole number of ticks"),
  number("controller.scheduler.period_s",             KNEECTL_FIELD(scheduler_period_s),                   "s",           required_if(pdt, kPdt, 20),                     gt(0),                     "period T after the dwell; a whole number of ticks"),
  number("controller.scheduler.fatigue_threshold",    KNEECTL_FIELD(loop.controller.scheduler.fatigue_threshold), "",     required_if(pdt_or_hysteresis, kPdtOrHysteresis, 0.95), closed(0, 1),      "mu_th: the motor takes over below it"),
  number("controller.scheduler.recovery_threshold",   KNEECTL_FIELD(loop.controller.scheduler.recovery_threshold), "",    required_if(hysteresis, kHysteresis, 0.98),     closed(0, 1),              "hysteresis: FES takes the knee back at or above it; > fatigue_threshold"),
  text  ("controller.open_loop.table_file",           KNEECTL_FIELD(open_loop_table_file),                                required_if(open_loop, kOpenLoop, 0),                                      "open_loop: CSV t_s,current_mA,tau_motor_Nm; each row holds until the next (path relative to the file; whole ticks, increasing; within the safety caps; at most 4096)"),
  number("controller.model.shank.mass_kg",               KNEECTL_FIELD(loop.controller.model.shank.mass_kg), "kg", same_as("plant.shank.mass_kg"), gt(0), "the controller's model: shank and foot mass"),
  number("controller.model.shank.com_distance_m",        KNEECTL_FIELD(loop.controller.model.shank.com_distance_m), "m", same_as("plant.shank.com_distance_m"), any(), "the controller's model: knee axis to the centre of mass, l_c"),
  number("controller.model.shank.inertia_kgm2",          KNEECTL_FIELD(loop.controller.model.shank.inertia_kgm2), "kg m^2", same_as("plant.shank.inertia_kgm2"), gt(0), "the controller's model: moment of inertia about the knee axis (not the centre of mass)"),
  number("controller.model.shank.gravity_mps2",          KNEECTL_FIELD(loop.controller.model.shank.gravity_mps2), "m/s^2", same_as("plant.shank.gravity_mps2"), any(), "the controller's model: gravitational acceleration g"),
  number("controller.model.shank.theta_eq_rad",          KNEECTL_FIELD(loop.controller.model.shank.theta_eq_rad), "rad", same_as("plant.shank.theta_eq_rad"), any(), "the controller's model: offset of theta from the hanging shank (spec 9.3)"),
  number("controller.model.passive.phi0_rad",            KNEECTL_FIELD(loop.controller.model.passive.phi0_rad), "rad", same_as("plant.passive.phi0_rad"), any(), "the controller's model: passive rest flexion (eq 2)"),
  number("controller.model.passive.d1",                  KNEECTL_FIELD(loop.controller.model.passive.d1), "N m/rad", same_as("plant.passive.d1"), any(), "the controller's model: passive stiffness (eq 2)"),
  number("controller.model.passive.d2",                  KNEECTL_FIELD(loop.controller.model.passive.d2), "N m s/rad", same_as("plant.passive.d2"), any(), "the controller's model: passive damping (eq 2)"),
  number("controller.model.passive.d3",                  KNEECTL_FIELD(loop.controller.model.passive.d3), "N m", same_as("plant.passive.d3"), any(), "the controller's model: flexion end stop gain (eq 2)"),
  number("controller.model.passive.d4",                  KNEECTL_FIELD(loop.controller.model.passive.d4), "1/rad", same_as("plant.passive.d4"), any(), "the controller's model: flexion end stop rate (eq 2)"),
  number("controller.model.passive.d5",                  KNEECTL_FIELD(loop.controller.model.passive.d5), "N m", same_as("plant.passive.d5"), any(), "the controller's model: extension end stop gain (eq 2)"),
  number("controller.model.passive.d6",                  KNEECTL_FIELD(loop.controller.model.passive.d6), "1/rad", same_as("plant.passive.d6"), any(), "the controller's model: extension end stop rate (eq 2)"),
  number("controller.model.muscle.c0",                   KNEECTL_FIELD(loop.controller.model.muscle.c0), "N m", same_as("plant.muscle.c0"), any(), "the controller's model: torque-angle curve, constant term (eq 3)"),
  number("controller.model.muscle.c1",                   KNEECTL_FIELD(loop.controller.model.muscle.c1), "N m/rad", same_as("plant.muscle.c1"), any(), "the controller's model: torque-angle curve, linear term (eq 3)"),
  number("controller.model.muscle.c2",                   KNEECTL_FIELD(loop.controller.model.muscle.c2), "N m/rad^2", same_as("plant.muscle.c2"), any(), "the controller's model: torque-angle curve, quadratic term (eq 3)"),
  number("controller.model.muscle.c3",                   KNEECTL_FIELD(loop.controller.model.muscle.c3), "s/rad", same_as("plant.muscle.c3"), any(), "the controller's model: force-velocity factor (eq 3)"),
  number("controller.model.muscle.activation_tau_s",     KNEECTL_FIELD(loop.controller.model.muscle.dynamics.activation_tau_s), "s", same_as("plant.muscle.activation_tau_s"), gt(0), "the controller's model: activation time constant T_a (eq 6)"),
  number("controller.model.muscle.fatigue_tau_s",        KNEECTL_FIELD(loop.controller.model.muscle.dynamics.fatigue_tau_s), "s", same_as("plant.muscle.fatigue_tau_s"), gt(0), "the controller's model: fatigue time constant T_f (eq 5)"),
  number("controller.model.muscle.recovery_tau_s",       KNEECTL_FIELD(loop.controller.model.muscle.dynamics.recovery_tau_s), "s", same_as("plant.muscle.recovery_tau_s"), gt(0), "the controller's model: recovery time constant T_r (eq 5)"),
  number("controller.model.muscle.mu_min",               KNEECTL_FIELD(loop.controller.model.muscle.dynamics.mu_min), "", same_as("plant.muscle.mu_min"), open(0, 1), "the controller's model: least fatigue factor mu_min (eq 5)"),
  number("controller.model.stimulator.threshold_current_mA", KNEECTL_FIELD(loop.controller.stimulator.threshold_current_mA), "mA", same_as("plant.stimulator.threshold_current_mA"), ge(0), "the controller's model: threshold current I_t (eq 4)"),
  number("controller.model.stimulator.saturation_current_mA", KNEECTL_FIELD(loop.controller.stimulator.saturation_current_mA), "mA", same_as("plant.stimulator.saturation_current_mA"), any(), "the controller's model: saturation current I_s (eq 4); must be > threshold_current_mA"),
  number("controller.fatigue_observer.activation_tau_s", KNEECTL_FIELD(loop.controller.observer.activation_tau_s), "s",    same_as("controller.model.muscle.activation_tau_s"),       gt(0),                     "the controller's model of T_a"),
  number("controller.fatigue_observer.fatigue_tau_s", KNEECTL_FIELD(loop.controller.observer.fatigue_tau_s),  "s",         same_as("controller.model.muscle.fatigue_tau_s"),          gt(0),                     "the controller's model of T_f"),
  number("controller.fatigue_observer.recovery_tau_s", KNEECTL_FIELD(loop.controller.observer.recovery_tau_s), "s",        same_as("controller.model.muscle.recovery_tau_s"),         gt(0),                     "the controller's model of T_r"),
  number("controller.fatigue_observer.mu_min",        KNEECTL_FIELD(loop.controller.observer.mu_min),      "",            same_as("controller.model.muscle.mu_min"),                 open(0, 1),                "the controller's model of mu_min"),
  angle ("controller.estimator.angle_noise_deg",     KNEECTL_FIELD(loop.controller.estimator.angle_noise_rad), "deg", fallback(0.1),                              gt(0),                     "fatigue_source estimator: sigma of the measured angle, R (docs/model.md 11)"),
  number("controller.estimator.torque_noise_Nm_sqrt_s", KNEECTL_FIELD(loop.controller.estimator.torque_noise_Nm_sqrt_s), "N m sqrt(s)", fallback(0.5),            ge(0),                     "estimator: process noise density of the joint torque, Q"),
  number("controller.estimator.activation_noise_per_sqrt_s", KNEECTL_FIELD(loop.controller.estimator.activation_noise_per_sqrt_s), "1/sqrt(s)", fallback(0.01), ge(0),                     "estimator: process noise density of the activation, Q"),
  number("controller.estimator.fatigue_noise_per_sqrt_s", KNEECTL_FIELD(loop.controller.estimator.fatigue_noise_per_sqrt_s), "1/sqrt(s)", fallback(0.14),       ge(0),                     "estimator: process noise density of mu while stimulated, at activation 1 (its variance scales with the activation), Q"),
  number("controller.estimator.recovery_noise_per_sqrt_s", KNEECTL_FIELD(loop.controller.estimator.recovery_noise_per_sqrt_s), "1/sqrt(s)", fallback(0.006),   ge(0),                     "estimator: process noise density of mu at any activation (eq 5's recovery term), Q"),
  number("controller.estimator.strength_noise_per_sqrt_s", KNEECTL_FIELD(loop.controller.estimator.strength_noise_per_sqrt_s), "1/sqrt(s)", fallback(1e-4),    ge(0),                     "estimator: process noise density of the strength scale s, Q"),
  number("controller.estimator.initial_strength_std", KNEECTL_FIELD(loop.controller.estimator.initial_strength_std), "",  fallback(0.3),                          ge(0),                     "estimator: sigma of s at the start (s = 1 is the model's strength)"),
  number("controller.estimator.disturbance_noise_Nm_per_sqrt_s", KNEECTL_FIELD(loop.controller.estimator.disturbance_noise_Nm_per_sqrt_s), "N m/sqrt(s)", fallback(0.0), ge(0),       "estimator: random-walk density of an unmodelled joint torque (a bias state in the filter); 0 leaves the state out"),
  number("controller.safety.max_current_mA",          KNEECTL_FIELD(loop.controller.safety.max_current_mA), "mA",      fallback(100.0),                                open_closed(0, kStimulatorHardLimit_mA), "cap on the stimulation current; research stimulators stop at 130 mA (docs/safety.md)"),
  number("controller.safety.max_torque_Nm",           KNEECTL_FIELD(loop.controller.safety.max_torque_Nm), "N m",       fallback(40.0),                                 open_closed(0, 200),       "cap on |motor torque|; at most 200 N m, above any knee orthosis motor's peak"),
  number("controller.safety.max_torque_rate_Nm_s",    KNEECTL_FIELD(loop.controller.safety.max_torque_rate_Nm_s),                 "N m/s",     off(kInf),                                      open_closed(0, 100000),    "slew limit on the motor torque; absent: none; at most 100000 (1000 N m per 10 ms tick is no limit: leave it out)"),
  angle ("controller.safety.theta_min_deg",           KNEECTL_FIELD(loop.controller.safety.theta_min_rad), "deg",       fallback(-20.0),                                closed(-30, 180),          "range of motion, flexion end: no command pushes further down; within [-30, 180] deg, the knee's anatomical span with room"),
  angle ("controller.safety.theta_max_deg",           KNEECTL_FIELD(loop.controller.safety.theta_max_rad), "deg",       fallback(90.0),                                 closed(-30, 180),          "range of motion, extension end (90 = straight leg): no command pushes further up; within [-30, 180] deg and > theta_min_deg"),
  angle ("controller.safety.theta_margin_deg",        KNEECTL_FIELD(loop.controller.safety.theta_margin_rad), "deg",    fallback(5.0),                                  closed(0, 30),             "a measured angle this far past the range is a fault; at most 30 deg, wider is no range check"),
  angle ("controller.safety.max_speed_deg_s",         KNEECTL_FIELD(loop.controller.safety.max_speed_rad_s), "deg/s",   fallback(200.0),                                open_closed(0, 2000),      "knee speed from successive samples above this is a fault; at most 2000 deg/s, twice the fastest knee motion"),
  angle ("controller.safety.max_step_deg",            KNEECTL_FIELD(loop.controller.safety.max_step_rad),  "deg",       fallback(10.0),                                 open_closed(0, 90),        "a sample this far from the last, per elapsed tick, is a sensor fault; at most 90 deg, a quarter turn in a tick is only a glitch"),
  count ("controller.safety.max_repeated_samples",    KNEECTL_FIELD(loop.controller.safety.max_repeated_samples),       fallback(5),                                    closed(0, 100),            "ticks a sample counter may repeat before it is a fault; at most 100 (1 s at 100 Hz) so a frozen sensor always ends in a fault"),
  count ("controller.safety.max_missing_samples",     KNEECTL_FIELD(loop.controller.safety.max_missing_samples),        fallback(5),                                    closed(0, 100),            "samples a counter may skip at once before it is a fault; at most 100"),
  count ("controller.safety.max_missed_ticks",        KNEECTL_FIELD(loop.controller.safety.max_missed_ticks),           fallback(5),                                    closed(0, 100),            "ticks the caller may miss in a row before it is a fault"),
  number("controller.safety.fault_damping_Nm_s_rad",  KNEECTL_FIELD(loop.controller.safety.fault_damping_Nm_s_rad), "N m s/rad", fallback(0.0),                           ge(0),                     "damping torque -b*speed while faulted, capped at max_torque_Nm and cut at the range ends; 0: no torque; at most 0.343 x controller.model inertia x rate_hz (26.4 for the paper knee at 100 Hz): above it the damper overshoots and, past 2 x, drives the knee (docs/safety.md)"),
  number("controller.safety.max_fault_damping_torque_Nm", KNEECTL_FIELD(loop.controller.safety.max_fault_damping_torque_Nm), "N m", fallback(0.0),                 closed(0, kMaxTorqueCap_Nm), "cap on the damping torque while faulted, below max_torque_Nm (a safe state that never pushes the limb hard); 0: max_torque_Nm alone"),
  choice("controller.handover.type",                 KNEECTL_FIELD(loop.controller.handover.type),        kHandoverTypes, fallback("instant"),                                                       "motor/FES hand-over: instant (paper) or blend (pre-activation, bumpless start, fade; docs/model.md 10)"),
  number("controller.handover.preactivate_s",         KNEECTL_FIELD(loop.controller.handover.preactivate_s), "s",        fallback(0.0),                                  closed(0, kMaxHandoverWindow_s), "blend: FES starts this long before a stage boundary that ends a motor phase"),
  number("controller.handover.fade_s",                KNEECTL_FIELD(loop.controller.handover.fade_s),      "s",         fallback(0.0),                                  closed(0, kMaxHandoverWindow_s), "blend: the outgoing actuator fades to 0 over this window after the switch"),
  boolean("controller.feedforward",                   KNEECTL_FIELD(loop.controller.handover.feedforward),             fallback(false),                                                           "add gravity minus passive torque at the reference: N m to the motor, u through eq 3 inverted at the estimated mu"),
  number("controller.safety.max_current_rate_mA_s",   KNEECTL_FIELD(loop.controller.stimulation.max_current_rate_mA_s),                "mA/s",      off(kInf),                                      gt(0),                     "slew limit on rises of the stimulation current (from the threshold current when off); absent: none; a stop is never rate-limited"),
  choice("controller.safety.on_stimulator_fault",     KNEECTL_FIELD(loop.controller.stimulation.on_stimulator_fault), kStimulatorFaultPolicies, fallback("motor_takes_over"),                            "a stimulator fault: 0 mA and the motor holds the knee from the estimated FES torque, or 0 mA and 0 N m (docs/safety.md)"),
  count ("stimulation.channel",                       KNEECTL_FIELD(loop.controller.stimulation.channel),               fallback(1),                                    closed(1, 8),              "stimulator channel (docs/stimulator.md)"),
  number("stimulation.frequency_hz",                  KNEECTL_FIELD(loop.controller.stimulation.frequency_hz), "Hz",    fallback(40.0),                                 gt(0),                     "pulse rate; 40 Hz gives fused quadriceps contractions without the faster fatigue of higher rates"),
  count ("stimulation.pulse_width_us",                KNEECTL_FIELD(loop.controller.stimulation.pulse_width_us),        fallback(300),                                  closed(10, 4095),          "width of each phase of the biphasic pulse"),
  count ("stimulation.interphase_us",                 KNEECTL_FIELD(loop.controller.stimulation.interphase_us),         fallback(100),                                  closed(10, 4095),          "0 mA gap between the two phases"),
  count ("stimulation.ramp_pulses",                   KNEECTL_FIELD(loop.controller.stimulation.ramp_pulses),           fallback(0),                                    closed(0, 15),             "the device's onset ramp, in pulses, when the channel starts"),
  number("stimulation.max_charge_per_phase_uC",       KNEECTL_FIELD(loop.controller.stimulation.max_charge_per_phase_uC), "uC", fallback(40.0),                         gt(0),                     "limit on I x pulse width; the current cap must keep it"),
  number("stimulation.electrode_area_cm2",            KNEECTL_FIELD(loop.controller.stimulation.electrode_area_cm2), "cm^2", fallback(50.0),                            gt(0),                     "area of the smaller electrode, for the current density"),
  number("stimulation.max_rms_current_density_mA_cm2", KNEECTL_FIELD(loop.controller.stimulation.max_rms_current_density_mA_cm2), "mA/cm^2", fallback(2.0),             gt(0),                     "limit on I sqrt(2 PW f) / area; 2: the level IEC 60601-2-10 asks the instructions to warn about"),
  count ("faults.seed",                               KNEECTL_FIELD(faults.seed),                                       fallback(0),                                    ge(0),                     "seed of the injected noise (same seed, same run)"),
  angle ("faults.sensor.noise_deg",                   KNEECTL_FIELD(faults.noise_rad),                     "deg",       fallback(0.0),                                  ge(0),                     "Gaussian noise on the measured angle, standard deviation"),
  angle ("faults.sensor.quantisation_deg",            KNEECTL_FIELD(faults.quantisation_rad),              "deg",       fallback(0.0),                                  ge(0),                     "encoder resolution; 0: exact"),
  number("faults.sensor.stuck_from_s",                KNEECTL_FIELD(fault_s.stuck_from_s),                 "s",         off(),                                          ge(0),                     "the angle holds its last value from then on, the sample counter still advancing"),
  number("faults.sensor.frozen_from_s",               KNEECTL_FIELD(fault_s.frozen_from_s),                "s",         off(),                                          ge(0),                     "the whole sample (angle and counter) repeats from then on"),
  number("faults.sensor.dropout_from_s",              KNEECTL_FIELD(fault_s.dropout_from_s),               "s",         off(),                                          ge(0),                     "the angle reads NaN from then, for dropout_s"),
  number("faults.sensor.dropout_s",                   KNEECTL_FIELD(fault_s.dropout_s),                    "s",         fallback(0.0),                                  ge(0),                     "length of the dropout"),
  number("faults.sensor.spike_at_s",                  KNEECTL_FIELD(fault_s.spike_at_s),                   "s",         off(),                                          ge(0),                     "one sample off by spike_deg"),
  angle ("faults.sensor.spike_deg",                   KNEECTL_FIELD(faults.spike_rad),                     "deg",       fallback(0.0),                                  any(),                     "size of the spike"),
  number("faults.timing.missed_from_s",               KNEECTL_FIELD(fault_s.missed_from_s),                "s",         off(),                                          ge(0),                     "the controller misses missed_ticks ticks in a row from then (commands held)"),
  count ("faults.timing.missed_ticks",                KNEECTL_FIELD(faults.missed_ticks),                               fallback(0),                                    closed(0, 1000000),        "how many ticks are missed"),
  number("faults.actuator.fes_delay_s",               KNEECTL_FIELD(fault_s.fes_delay_s),                  "s",         fallback(0.0),                                  closed(0, 1),              "electromechanical delay between the stimulation command and the muscle"),
  number("faults.disturbance.torque_Nm",              KNEECTL_FIELD(faults.disturbance_Nm),                "N m",       fallback(0.0),                                  any(),                     "external torque on the knee (extension positive) ..."),
  number("faults.disturbance.from_s",                 KNEECTL_FIELD(fault_s.disturbance_from_s),           "s",         fallback(0.0),                                  ge(0),                     "... from this time on"),
  number("faults.stimulator.electrode_error_at_s",    KNEECTL_FIELD(fault_s.electrode_error_at_s),         "s",         off(),                                          ge(0),                     "the electrode comes off then: no stimulation reaches the muscle, and the stimulator reports the fault at that tick"),
  number("faults.stimulator.link_lost_at_s",         KNEECTL_FIELD(fault_s.link_lost_at_s),               "s",         off(),                                          ge(0),                     "the stimulator stops answering then: it stops stimulating, and the driver reports the fault at that tick"),
  number("faults.clear_fault_at_s",                   KNEECTL_FIELD(fault_s.clear_fault_at_s),             "s",         off(),                                          ge(0),                     "clear_fault() is called just before this tick (simulated recovery)"),
};
// clang-format on

// Older names that still work, each with one warning.
constexpr KeyAlias kKeyAliases[] = {{"controller.robot_pid", "controller.motor_pid"}};

}  // namespace

std::span<const Key> config_schema() { return kSchema; }
std::span<const KeyAlias> config_key_aliases() { return kKeyAliases; }

// The config word of an enum value, from the same option tables the loader
// reads (the first name where an alias follows; every name is a literal, so
// data() ends in a NUL).
template <typename Enum, std::size_t N>
const char* word_of(const Option (&options)[N], Enum e) noexcept {
  for (const Option& o : options)
    if (o.value == static_cast<int>(e)) return o.name.data();
  return "?";
}

}  // namespace schema

const char* to_string(Integrator integrator) noexcept { return schema::word_of(schema::kIntegrators, integrator); }
const char* to_string(SchedulerType type) noexcept { return schema::word_of(schema::kSchedulerTypes, type); }
const char* to_string(ReferenceType type) noexcept { return schema::word_of(schema::kReferenceTypes, type); }
const char* to_string(TransferPolicy policy) noexcept { return schema::word_of(schema::kTransfers, policy); }
const char* to_string(FatigueSource source) noexcept { return schema::word_of(schema::kFatigueSources, source); }

}  // namespace kneectl
