#include "config_loader.hpp"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/exceptions.h>
#include <yaml-cpp/mark.h>
#include <yaml-cpp/parser.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <system_error>
#include <utility>

#include "text_format.hpp"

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

constexpr Option kIntegrators[] = {{"rk4", Integrator::rk4}, {"cvode", Integrator::cvode}};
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
  number("controller.motor_pid.integral_min",         KNEECTL_FIELD(motor_integral_min),                  "N m",  off(),                                          le(0),                     "motor PID: lower clamp of the integral term ki*I, output units; absent: none"),
  number("controller.motor_pid.integral_max",         KNEECTL_FIELD(motor_integral_max),                  "N m",  off(),                                          ge(0),                     "motor PID: upper clamp of the integral term ki*I, output units; absent: none"),
  number("controller.motor_pid.derivative_filter_tau_s", KNEECTL_FIELD(loop.controller.motor_pid.derivative_filter_tau_s), "s", fallback(0.0),                       ge(0),                     "motor PID: first-order filter on the D input; 0: off"),
  choice("controller.motor_pid.derivative_on",        KNEECTL_FIELD(loop.controller.motor_pid.derivative_on), kDerivativeOns, fallback("error"),                                                    "motor PID: D on the error (paper) or on the measurement (no reference kick)"),
  number("controller.fes_pid.kp",                     KNEECTL_FIELD(loop.controller.fes_pid.gains.kp),     "1/rad",       required(),                                     any(),                     "FES PID proportional gain (output u in [0, 1])"),
  number("controller.fes_pid.ki",                     KNEECTL_FIELD(loop.controller.fes_pid.gains.ki),     "1/(rad s)",   required(),                                     any(),                     "FES PID integral gain"),
  number("controller.fes_pid.kd",                     KNEECTL_FIELD(loop.controller.fes_pid.gains.kd),     "s/rad",       required(),                                     any(),                     "FES PID derivative gain"),
  choice("controller.fes_pid.anti_windup",          KNEECTL_FIELD(loop.controller.fes_pid.anti_windup), kAntiWindups, fallback("none"),                                                          "FES (u) PID: integrator protection when the output is limited (docs/pid.md)"),
  number("controller.fes_pid.tracking_time_constant_s", KNEECTL_FIELD(loop.controller.fes_pid.tracking_time_constant_s), "s", fallback(0.0),                     ge(0),                     "FES (u) PID: back-calculation T_t; 0: sqrt(kd/ki), else kp/ki (docs/pid.md)"),
  number("controller.fes_pid.integral_min",         KNEECTL_FIELD(fes_integral_min),                  "",  off(),                                          le(0),                     "FES (u) PID: lower clamp of the integral term ki*I, output units; absent: none"),
  number("controller.fes_pid.integral_max",         KNEECTL_FIELD(fes_integral_max),                  "",  off(),                                          ge(0),                     "FES (u) PID: upper clamp of the integral term ki*I, output units; absent: none"),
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
  number("controller.safety.max_current_mA",          KNEECTL_FIELD(loop.controller.safety.max_current_mA), "mA",      fallback(100.0),                                open_closed(0, 130),       "cap on the stimulation current; research stimulators stop at 130 mA (docs/safety.md)"),
  number("controller.safety.max_torque_Nm",           KNEECTL_FIELD(loop.controller.safety.max_torque_Nm), "N m",       fallback(40.0),                                 open_closed(0, 200),       "cap on |motor torque|; at most 200 N m, above any knee orthosis motor's peak"),
  number("controller.safety.max_torque_rate_Nm_s",    KNEECTL_FIELD(max_torque_rate_Nm_s),                 "N m/s",     off(),                                          open_closed(0, 100000),    "slew limit on the motor torque; absent: none; at most 100000 (1000 N m per 10 ms tick is no limit: leave it out)"),
  angle ("controller.safety.theta_min_deg",           KNEECTL_FIELD(loop.controller.safety.theta_min_rad), "deg",       fallback(-20.0),                                closed(-30, 180),          "range of motion, flexion end: no command pushes further down; within [-30, 180] deg, the knee's anatomical span with room"),
  angle ("controller.safety.theta_max_deg",           KNEECTL_FIELD(loop.controller.safety.theta_max_rad), "deg",       fallback(90.0),                                 closed(-30, 180),          "range of motion, extension end (90 = straight leg): no command pushes further up; within [-30, 180] deg and > theta_min_deg"),
  angle ("controller.safety.theta_margin_deg",        KNEECTL_FIELD(loop.controller.safety.theta_margin_rad), "deg",    fallback(5.0),                                  closed(0, 30),             "a measured angle this far past the range is a fault; at most 30 deg, wider is no range check"),
  angle ("controller.safety.max_speed_deg_s",         KNEECTL_FIELD(loop.controller.safety.max_speed_rad_s), "deg/s",   fallback(200.0),                                open_closed(0, 2000),      "knee speed from successive samples above this is a fault; at most 2000 deg/s, twice the fastest knee motion"),
  angle ("controller.safety.max_step_deg",            KNEECTL_FIELD(loop.controller.safety.max_step_rad),  "deg",       fallback(10.0),                                 open_closed(0, 90),        "a sample this far from the last, per elapsed tick, is a sensor fault; at most 90 deg, a quarter turn in a tick is only a glitch"),
  count ("controller.safety.max_repeated_samples",    KNEECTL_FIELD(loop.controller.safety.max_repeated_samples),       fallback(5),                                    closed(0, 100),            "ticks a sample counter may repeat before it is a fault; at most 100 (1 s at 100 Hz) so a frozen sensor always ends in a fault"),
  count ("controller.safety.max_missing_samples",     KNEECTL_FIELD(loop.controller.safety.max_missing_samples),        fallback(5),                                    closed(0, 100),            "samples a counter may skip at once before it is a fault; at most 100"),
  count ("controller.safety.max_missed_ticks",        KNEECTL_FIELD(loop.controller.safety.max_missed_ticks),           fallback(5),                                    closed(0, 100),            "ticks the caller may miss in a row before it is a fault"),
  number("controller.safety.fault_damping_Nm_s_rad",  KNEECTL_FIELD(loop.controller.safety.fault_damping_Nm_s_rad), "N m s/rad", fallback(0.0),                           ge(0),                     "damping torque -b*speed while faulted, capped at max_torque_Nm and cut at the range ends; 0: no torque; at most 0.343 x controller.model inertia x rate_hz (26.4 for the paper knee at 100 Hz): above it the damper overshoots and, past 2 x, drives the knee (docs/safety.md)"),
  choice("controller.handover.type",                 KNEECTL_FIELD(loop.controller.handover.type),        kHandoverTypes, fallback("instant"),                                                       "motor/FES hand-over: instant (paper) or blend (pre-activation, bumpless start, fade; docs/model.md 10)"),
  number("controller.handover.preactivate_s",         KNEECTL_FIELD(loop.controller.handover.preactivate_s), "s",        fallback(0.0),                                  closed(0, 60),             "blend: FES starts this long before a stage boundary that ends a motor phase"),
  number("controller.handover.fade_s",                KNEECTL_FIELD(loop.controller.handover.fade_s),      "s",         fallback(0.0),                                  closed(0, 60),             "blend: the outgoing actuator fades to 0 over this window after the switch"),
  boolean("controller.feedforward",                   KNEECTL_FIELD(loop.controller.handover.feedforward),             fallback(false),                                                           "add gravity minus passive torque at the reference: N m to the motor, u through eq 3 inverted at the estimated mu"),
  number("controller.safety.max_current_rate_mA_s",   KNEECTL_FIELD(max_current_rate_mA_s),                "mA/s",      off(),                                          gt(0),                     "slew limit on rises of the stimulation current (from the threshold current when off); absent: none; a stop is never rate-limited"),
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

}  // namespace schema

namespace {

using schema::Key;
using schema::KeyAlias;
using schema::Presence;
using schema::Type;

// `extends: base.yaml` (a path relative to the file) reads base.yaml first;
// the file's own keys win. Chains are at most this many files long.
constexpr const char* kExtendsKey = "extends";
constexpr std::size_t kMaxExtendsChain = 8;

// Tick counts must stay exact in a double (t_k = k / rate_hz).
constexpr double kMaxTicks = 9007199254740992.0;  // 2^53
// seconds · rate_hz within this relative distance of an integer is that integer
// (10.0 s · 100 Hz is exact, 0.29 s · 100 Hz is 28.999999999999996).
constexpr double kWholeTickTolerance = 1e-9;
// Longest value or key shown back in a message.
constexpr std::size_t kMaxShown = 60;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

// Printable, bounded rendering of text taken from the input.
std::string shown(std::string_view text, std::size_t max_shown = kMaxShown) {
  std::string out;
  const std::size_t n = std::min(text.size(), max_shown);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f || c >= 0x80) {
      static constexpr char hex[] = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 0xf];
    } else if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else {
      out += static_cast<char>(c);
    }
  }
  if (text.size() > n) out += "...";
  return out;
}

std::string in_quotes(std::string_view text) { return "\"" + shown(text) + "\""; }

std::string format_line(const std::string& file, const std::string& key_path, std::size_t line,
                        const std::string& problem, bool from_override) {
  // A key path can hold whatever the file's keys hold (a quoted "a\nb"):
  // escaped like any other input text, so the message stays one line.
  constexpr std::size_t kMaxKeyShown = 200;
  std::string out = shown(file, std::numeric_limits<std::size_t>::max());
  if (from_override) {
    out += ": --set " + shown(key_path, kMaxKeyShown);
  } else {
    if (line != 0) out += ":" + std::to_string(line);
    if (!key_path.empty()) out += ": " + shown(key_path, kMaxKeyShown);
  }
  return out + ": " + problem;
}


std::size_t line_of(const YAML::Mark& mark) {
  if (mark.is_null() || mark.line < 0) return 0;
  return static_cast<std::size_t>(mark.line) + 1;
}


// Text that cannot be YAML at all: NUL and other control bytes, broken UTF-8.
// Returns the problem and its 1-based line, or nullopt.
std::optional<std::pair<std::size_t, std::string>> text_problem(const std::string& text) {
  std::size_t line = 1;
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') ++line;
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f)
        return std::pair{line, "not a YAML text file (control byte " + shown(text.substr(i, 1)) + ")"};
      ++i;
      continue;
    }
    const std::size_t len = c >= 0xf0 && c < 0xf5 ? 4 : c >= 0xe0 ? 3 : c >= 0xc2 && c < 0xe0 ? 2 : 0;
    bool ok = len != 0 && i + len <= text.size();
    for (std::size_t j = 1; ok && j < len; ++j) ok = (static_cast<unsigned char>(text[i + j]) & 0xc0) == 0x80;
    if (!ok) return std::pair{line, "not a YAML text file (invalid UTF-8 byte " + shown(text.substr(i, 1)) + ")"};
    i += len;
  }
  return std::nullopt;
}

// ---- the schema's shape ------------------------------------------------------------------
class Schema {
 public:
  Schema(std::span<const Key> keys, std::span<const KeyAlias> aliases) : keys_(keys), aliases_(aliases) {
    for (const Key& k : keys_) {
      leaves_.emplace(k.path, &k);
      for (std::size_t dot = k.path.find('.'); dot != std::string_view::npos; dot = k.path.find('.', dot + 1))
        sections_.emplace(k.path.substr(0, dot));
    }
  }

  [[nodiscard]] std::span<const Key> keys() const { return keys_; }
  [[nodiscard]] const Key* leaf(std::string_view path) const {
    const auto it = leaves_.find(path);
    return it == leaves_.end() ? nullptr : it->second;
  }
  [[nodiscard]] bool is_leaf(std::string_view path) const { return leaf(path) != nullptr; }
  [[nodiscard]] bool is_section(std::string_view path) const { return sections_.count(path) != 0; }

  // The current path of a renamed key or section, and the alias that renamed it
  // (nullptr when `path` is not under an alias).
  [[nodiscard]] std::pair<std::string, const KeyAlias*> resolve(const std::string& path) const {
    for (const KeyAlias& a : aliases_) {
      if (path.size() >= a.old_path.size() && std::string_view(path).substr(0, a.old_path.size()) == a.old_path &&
          (path.size() == a.old_path.size() || path[a.old_path.size()] == '.'))
        return {std::string(a.new_path) + path.substr(a.old_path.size()), &a};
    }
    return {path, nullptr};
  }

  // Direct children of a section ("" = top level), in schema order.
  [[nodiscard]] std::vector<std::string> children_of(std::string_view section) const {
    std::vector<std::string> out;
    for (const Key& k : keys_) {
      std::string_view rest;
      if (section.empty()) {
        rest = k.path;
      } else if (k.path.size() > section.size() && k.path.substr(0, section.size()) == section &&
                 k.path[section.size()] == '.') {
        rest = k.path.substr(section.size() + 1);
      } else {
        continue;
      }
      std::string child{rest.substr(0, rest.find('.'))};
      if (std::find(out.begin(), out.end(), child) == out.end()) out.push_back(std::move(child));
    }
    return out;
  }

  static std::string list(const std::vector<std::string>& names) {
    std::string out;
    for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
    return out;
  }

  [[nodiscard]] std::string unknown_key_problem(const std::string& prefix, const std::string& path) const {
    std::string problem = "unknown key";
    // Nearest valid path (sections and leaves); a key that exists at another
    // level (same last component) counts as near.
    std::string_view best_path;
    std::size_t best = std::numeric_limits<std::size_t>::max();
    const auto last_of = [](std::string_view p) { return p.substr(p.rfind('.') == std::string_view::npos ? 0 : p.rfind('.') + 1); };
    const std::string_view last = last_of(path);
    const auto consider = [&](std::string_view c) {
      const std::size_t d = last_of(c) == last ? 1 : edit_distance(std::string_view(path).substr(0, 128), c);
      if (d < best || (d == best && c < best_path)) {
        best = d;
        best_path = c;
      }
    };
    for (const std::string_view s : sections_) consider(s);
    for (const auto& [leaf, key] : leaves_) consider(leaf);
    if (best <= std::max<std::size_t>(2, path.size() / 4)) problem += " (did you mean " + std::string(best_path) + "?)";
    std::string section = prefix;  // an override may name a section that does not exist either
    while (!section.empty() && !is_section(section))
      section = section.rfind('.') == std::string::npos ? std::string() : section.substr(0, section.rfind('.'));
    problem += "; valid keys " + (section.empty() ? std::string("at the top level") : "in " + section) + ": " +
               list(children_of(section));
    return problem;
  }

 private:
  std::span<const Key> keys_;
  std::span<const KeyAlias> aliases_;
  std::map<std::string_view, const Key*> leaves_;
  std::set<std::string_view> sections_;
};

// A leaf value before it is typed: where it came from and its text.
struct RawValue {
  std::string text;
  bool null = false;   // YAML null: `key:`, `~`, `null`
  bool plain = true;   // plain scalar (not quoted, not tagged)
  std::string tag;     // the explicit tag when not plain
  std::size_t line = 0;
  bool from_override = false;
  std::string written_path;  // as given, when that was a deprecated alias
  std::string file;          // the file that gave it, when another than the loader's (extends:)
};

// What a YAML node is, for the walk and its messages.
enum class NodeKind : std::uint8_t { scalar, null, mapping, sequence, alias_of_mapping, alias };

std::string describe(NodeKind kind, const std::string& text) {
  switch (kind) {
    case NodeKind::mapping: return "a mapping";
    case NodeKind::sequence: return "a sequence";
    case NodeKind::scalar: return "the value " + in_quotes(text);
    case NodeKind::null: return "no value";
    case NodeKind::alias_of_mapping: return "an alias of a mapping (write the keys out here)";
    case NodeKind::alias: return "an alias";
  }
  return "something else";
}

class Loader;
std::string read_file(const std::string& path, const LoaderLimits& limits);

// ---- the walk ---------------------------------------------------------------------------
// yaml-cpp 0.7 (Debian 12) can loop forever on a stream it does not accept.
// SingleDocParser::HandleNode emits a null node, without consuming it, for a
// token that cannot start a node (a stray `,`: "," alone, "  a: 1\n, ").
// Parser::HandleNextDocument then reports a document every time it is asked
// and never reaches the end of the stream, so YAML::LoadAll, which asks until
// it hears "no more", appends null documents until memory runs out (fixed
// upstream after 0.7 by yaml-cpp PR #1319). YAML::Load asks once, so it ends,
// but it silently drops whatever follows the first document, junk included.
//
// So no YAML::Node is built: the events of YAML::Parser go straight into a
// strict walk of the schema. Every key is checked when it is seen, only
// known sections are entered, every collection at a value's place is an
// error at its first event, and the first problem stops the parse. What is
// kept is bounded by the schema, whatever the input's size, depth or aliases.
// A document that starts where the previous one started is that stuck token,
// and an error; any other second document is an error at its first node.
// Inside a document yaml-cpp's loops all consume a token or throw, and its
// DepthGuard bounds recursion; the scanner loops of older releases ("[:",
// "{:", yaml-cpp issue #499) throw in 0.7 (tests/cli has them all). What
// remains is linear in the input (capped by LoaderLimits::max_file_bytes):
// the scanner holds a flow collection's tokens until it knows whether the
// collection is a key, so a 1 MiB `[1,1,...` costs ~0.5 s of CPU and
// ~150 MB before its first event, which is then the error.
class Walker final : public YAML::EventHandler {
 public:
  enum class Mode : std::uint8_t { document, single_value };

  Walker(Loader& loader, Mode mode, const std::string& text, const std::string& override_path = {})
      : loader_(loader), mode_(mode), text_(text), override_path_(override_path) {}

  // Runs the whole stream. Throws ConfigError.
  void run();

  // single_value mode: the value; document mode: whether the root was null.
  RawValue value;
  bool root_null = false;
  std::size_t documents = 0;

  void OnDocumentStart(const YAML::Mark& mark) override;
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { node(NodeKind::null, mark, "", ""); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override;
  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                const std::string& text) override {
    if (anchor != YAML::NullAnchor) anchors_[anchor] = Anchored{NodeKind::scalar, text, tag};
    node(NodeKind::scalar, mark, tag, text);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    node(NodeKind::sequence, mark, tag, "");  // never accepted: throws
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    if (anchor != YAML::NullAnchor) anchors_[anchor] = Anchored{NodeKind::mapping, "", tag};
    node(NodeKind::mapping, mark, tag, "");
  }
  void OnMapEnd() override {
    if (!stack_.empty()) stack_.pop_back();
  }

 private:
  struct Frame {
    std::string prefix;                       // "" for the top level
    std::string written_prefix;               // ... as written (under a deprecated alias, maybe)
    std::map<std::string, std::pair<std::size_t, std::string>> seen;  // current key name -> line, name as written
    bool want_key = true;
    std::string key_path;     // the key whose value comes next
    std::string key_written;  // ... as written (a deprecated alias, maybe)
    std::size_t key_line = 0;
  };
  struct Anchored {
    NodeKind kind;
    std::string text;
    std::string tag;
  };

  void node(NodeKind kind, const YAML::Mark& mark, const std::string& tag, const std::string& text);
  void key(Frame& frame, const YAML::Mark& mark, const std::string& name);
  [[noreturn]] void fail(const std::string& key_path, std::size_t line, const std::string& problem) const;
  [[noreturn]] void fail_not_yaml(std::size_t line, const std::string& problem) const;
  [[noreturn]] void fail_second_document() const;

  Loader& loader_;
  Mode mode_;
  const std::string& text_;
  std::string override_path_;
  std::vector<Frame> stack_;
  std::map<YAML::anchor_t, Anchored> anchors_;
  bool root_done_ = false;
  YAML::Mark document_start_;  // of the current document
  YAML::Mark second_start_;    // of the second document, when there is one
};

class Loader {
 public:
  Loader(std::string source, const LoaderLimits& limits, std::span<const Key> keys,
         std::span<const KeyAlias> aliases)
      : source_(std::move(source)), limits_(limits), schema_(keys, aliases) {}

  [[noreturn]] void fail(const std::string& key_path, std::size_t line, const std::string& problem,
                         bool from_override = false) const {
    throw ConfigError(source_, key_path, line, problem, from_override);
  }
  [[noreturn]] void fail_at(const std::string& key_path, const RawValue& v, const std::string& problem) const {
    const std::string& path = v.written_path.empty() ? key_path : v.written_path;
    if (!v.file.empty()) throw ConfigError(v.file, path, v.line, problem + " (" + extends_chain_ + ")");
    fail(path, v.line, problem, v.from_override);
  }
  void warn(const std::string& key_path, std::size_t line, const std::string& problem, bool from_override) {
    warnings_.push_back(format_line(source_, key_path, line, problem, from_override));
  }

  [[nodiscard]] const Schema& schema() const { return schema_; }

  // A leaf from the file; `path` is current (aliases resolved).
  void set_value(const std::string& path, RawValue v) { values_[path] = std::move(v); }
  [[nodiscard]] const RawValue* find(const std::string& path) const {
    const auto it = values_.find(path);
    return it == values_.end() ? nullptr : &it->second;
  }

  // ---- structure ------------------------------------------------------------------
  void read_document(const std::string& text) {
    if (const auto bad = text_problem(text)) fail("", bad->first, bad->second);
    Walker walker(*this, Walker::Mode::document, text);
    walker.run();
    if (walker.documents == 0)
      fail("", 0, "the file is empty or only comments; expected a YAML mapping with plant, controller, simulation");
    if (walker.root_null)
      fail("", 0, "the file is an empty YAML document; expected a mapping with plant, controller, simulation");
  }

  void apply(const Override& o) {
    const auto [path, alias] = schema_.resolve(o.key_path);
    if (schema_.is_section(path))
      fail(o.key_path, 0, "is a section, not a value; set one of its keys: " + Schema::list(schema_.children_of(path)),
           true);
    if (!schema_.is_leaf(path)) {
      const std::size_t dot = o.key_path.rfind('.');
      fail(o.key_path, 0,
           schema_.unknown_key_problem(dot == std::string::npos ? "" : o.key_path.substr(0, dot), o.key_path), true);
    }
    if (o.value.size() > limits_.max_override_bytes)
      fail(o.key_path, 0, "value is longer than " + std::to_string(limits_.max_override_bytes) + " bytes", true);
    if (const auto bad = text_problem(o.value)) fail(o.key_path, 0, "value is " + bad->second, true);
    Walker walker(*this, Walker::Mode::single_value, o.value, o.key_path);
    walker.run();
    if (alias != nullptr) warn(o.key_path, 0, "deprecated alias of " + path, true);
    RawValue v = walker.value;
    v.from_override = true;
    v.line = 0;
    if (alias != nullptr) v.written_path = o.key_path;
    values_[path] = std::move(v);
  }

  [[nodiscard]] Scenario build();

  // ---- extends: (read_chain below) --------------------------------------------------
  struct Extends {
    std::string path;  // as written, relative to the file that names it
    std::size_t line = 0;
  };
  void set_extends(Extends e) { extends_ = std::move(e); }
  [[nodiscard]] const std::optional<Extends>& extends() const { return extends_; }
  [[nodiscard]] const std::string& source() const { return source_; }
  [[nodiscard]] const LoaderLimits& limits() const { return limits_; }
  // A file further up the chain: its values where this file and the nearer
  // ones gave none. `chain` names the files for messages.
  void adopt(Loader& layer, const std::string& chain) {
    for (auto& [path, v] : layer.values_) {
      if (values_.count(path) != 0) continue;
      v.file = layer.source_;
      values_.emplace(path, std::move(v));
    }
    warnings_.insert(warnings_.end(), layer.warnings_.begin(), layer.warnings_.end());
    extends_chain_ = chain;
  }

 private:
  // ---- typed reads ------------------------------------------------------------------
  [[nodiscard]] double to_number(const std::string& path, const RawValue& v, const std::string& expected) const {
    const std::string prefix = "expected " + expected + ", got ";
    if (v.null) fail_at(path, v, prefix + "no value");
    if (!v.plain)
      fail_at(path, v,
              prefix + (v.tag == "!" ? "the quoted string " : "a value tagged " + shown(v.tag) + " ") + in_quotes(v.text));
    std::string_view text = v.text;
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    double out = 0.0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    if (ec == std::errc::result_out_of_range)
      fail_at(path, v, prefix + in_quotes(v.text) + " (out of the range of a double)");
    if (text.empty() || ec != std::errc{} || ptr != text.data() + text.size() || !std::isfinite(out))
      fail_at(path, v, prefix + in_quotes(v.text));
    return out;
  }

  [[nodiscard]] std::uint64_t to_count(const std::string& path, const RawValue& v, const schema::Range& r) const {
    const std::string prefix = "expected a whole number" + (r.text().empty() ? std::string() : " " + r.text()) + ", got ";
    if (v.null) fail_at(path, v, prefix + "no value");
    std::string_view text = v.text;
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    std::uint64_t out = 0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    if (!v.plain || text.empty() || ec != std::errc{} || ptr != text.data() + text.size() ||
        !r.contains(static_cast<double>(out)))
      fail_at(path, v, prefix + in_quotes(v.text));
    return out;
  }

  [[nodiscard]] bool to_flag(const std::string& path, const RawValue& v) const {
    const std::string prefix = "expected true or false, got ";
    if (v.null) fail_at(path, v, prefix + "no value");
    if (v.plain) {
      if (v.text == "true" || v.text == "True" || v.text == "TRUE") return true;
      if (v.text == "false" || v.text == "False" || v.text == "FALSE") return false;
    }
    fail_at(path, v, prefix + in_quotes(v.text));
  }

  [[nodiscard]] int to_choice(const Key& k, const RawValue& v) {
    const std::string path(k.path);
    std::string names;
    for (const schema::Option& o : k.options) names += (names.empty() ? "" : ", ") + std::string(o.name);
    const std::string prefix = "expected one of " + names + ", got ";
    if (v.null) fail_at(path, v, prefix + "no value");
    if (!(v.plain || v.tag == "!")) fail_at(path, v, prefix + "a value tagged " + shown(v.tag));
    std::string_view nearest;
    std::size_t best = std::numeric_limits<std::size_t>::max();
    for (const schema::Option& o : k.options) {
      if (v.text == o.name) return o.value;
      if (!o.alias.empty() && v.text == o.alias) {
        warn(path, v.line, std::string(o.alias) + " is a deprecated alias of " + std::string(o.name), v.from_override);
        return o.value;
      }
      const std::size_t d = edit_distance(std::string_view(v.text).substr(0, 64), o.name);
      if (d < best) {
        best = d;
        nearest = o.name;
      }
    }
    std::string problem = prefix + in_quotes(v.text);
    if (best <= 2) problem += " (did you mean " + std::string(nearest) + "?)";
    fail_at(path, v, problem);
  }

  static std::string expected_number(const schema::Range& r) {
    return "a finite number" + (r.text().empty() ? std::string() : " " + r.text());
  }

  // The value of one row, typed, range-checked, or its default.
  [[nodiscard]] schema::Value read(const Key& k, const Scenario& s, const std::map<std::string_view, schema::Value>& done) {
    const std::string path(k.path);
    schema::Value out;
    const RawValue* v = find(path);
    if (v == nullptr) {
      const Presence& p = k.presence;
      switch (p.kind) {
        case Presence::Kind::required: fail(path, 0, "required key is missing");
        case Presence::Kind::required_if:
          if (p.when(s)) fail(path, 0, "required key is missing (required when " + std::string(p.text) + ")");
          break;
        case Presence::Kind::off: out.present = false; return out;
        case Presence::Kind::same_as: return done.at(p.text);
        case Presence::Kind::fallback:
          if (k.type == Type::choice) {
            for (const schema::Option& o : k.options)
              if (o.name == p.text) out.choice = o.value;
            return out;
          }
          break;
      }
      out.number = k.type == Type::angle ? p.value * kRadPerDeg : p.value;
      if (k.type == Type::count) out.count = static_cast<std::uint64_t>(p.value);  // a test checks it is in range
      out.flag = p.value != 0.0;
      return out;
    }
    switch (k.type) {
      case Type::number:
      case Type::angle: {
        const std::string expected = expected_number(k.range);
        out.number = to_number(path, *v, expected);
        if (!k.range.contains(out.number)) fail_at(path, *v, "expected " + expected + ", got " + in_quotes(v->text));
        if (k.type == Type::angle) out.number *= kRadPerDeg;
        break;
      }
      case Type::count:
        out.count = to_count(path, *v, k.range);
        out.number = static_cast<double>(out.count);
        break;
      case Type::boolean: out.flag = to_flag(path, *v); break;
      case Type::choice: out.choice = to_choice(k, *v); break;
      case Type::text:
        if (v->null || v->text.empty() || !(v->plain || v->tag == "!")) fail_at(path, *v, "expected a file name, got " + (v->null ? std::string("no value") : in_quotes(v->text)));
        out.text = v->text;
        break;
    }
    return out;
  }

  // controller.reference.table_file: `t_s,angle_deg` lines (a header line
  // of those names, blank lines and # comments allowed), relative to the file
  // that names it (to the working directory from --set). Read whenever the
  // key is given, so a wrong name is an error under any reference type.
  void read_table(Scenario& s) const {
    namespace fs = std::filesystem;
    const std::string key = "controller.reference.table_file";
    const RawValue& v = *find(key);
    const std::string& from = v.file.empty() ? source_ : v.file;
    const fs::path rel(s.reference_table_file);
    const std::string file = v.from_override || rel.is_absolute() ? rel.string()
                                                                  : (fs::path(from).parent_path() / rel).lexically_normal().string();
    std::string text;
    try {
      text = read_file(file, limits_);
    } catch (const ConfigError& e) {
      fail_at(key, v, file + ": " + e.problem());
    }
    auto table = std::make_shared<ReferenceTable<double>>();
    constexpr double kMaxSegmentTicks = 16777216.0;  // 2^24: a segment's tick count stays exact in float
    std::size_t line = 0;
    double last_ticks = -1.0;
    for (std::size_t at = 0; at < text.size();) {
      const std::size_t end = std::min(text.find('\n', at), text.size());
      std::string_view row = std::string_view(text).substr(at, end - at);
      at = end + 1;
      ++line;
      if (!row.empty() && row.back() == '\r') row.remove_suffix(1);
      while (!row.empty() && (row.front() == ' ' || row.front() == '\t')) row.remove_prefix(1);
      if (row.empty() || row.front() == '#') continue;
      const auto bad = [&](const std::string& problem) {
        fail_at(key, v, file + ":" + std::to_string(line) + ": " + problem);
      };
      if (table->count == 0 && last_ticks < 0 && row == "t_s,angle_deg") continue;
      const std::size_t comma = row.find(',');
      double t = 0, deg = 0;
      const auto number = [](std::string_view x, double& out) {
        while (!x.empty() && x.back() == ' ') x.remove_suffix(1);
        while (!x.empty() && x.front() == ' ') x.remove_prefix(1);
        const auto [ptr, ec] = std::from_chars(x.data(), x.data() + x.size(), out);
        return !x.empty() && ec == std::errc{} && ptr == x.data() + x.size() && std::isfinite(out);
      };
      if (comma == std::string_view::npos || !number(row.substr(0, comma), t) || !number(row.substr(comma + 1), deg))
        bad("expected t_s,angle_deg (two finite numbers), got " + in_quotes(row));
      if (table->count == ReferenceTable<double>::kCapacity)
        bad("more than " + std::to_string(ReferenceTable<double>::kCapacity) + " points");
      const double x = t * s.rate_hz;
      const double n = std::round(x);
      if (!(t >= 0) || n > kMaxTicks) bad("expected a time >= 0 s and at most 2^53 ticks, got " + in_quotes(row));
      if (std::abs(x - n) > kWholeTickTolerance * std::max(1.0, n))
        bad("expected a time that is a whole number of ticks at simulation.rate_hz, got " + in_quotes(row));
      if (!(n > last_ticks)) bad("expected times increasing from row to row, got " + in_quotes(row));
      if (last_ticks >= 0 && n - last_ticks > kMaxSegmentTicks)
        bad("expected at most 2^24 ticks between two points, got " + in_quotes(row));
      const double theta_min_deg = s.loop.controller.safety.theta_min_rad / kRadPerDeg;
      const double theta_max_deg = s.loop.controller.safety.theta_max_rad / kRadPerDeg;
      if (!(deg * kRadPerDeg >= s.loop.controller.safety.theta_min_rad &&
            deg * kRadPerDeg <= s.loop.controller.safety.theta_max_rad))
        bad("expected an angle inside the range of motion [" + number_text(theta_min_deg) + ", " +
            number_text(theta_max_deg) + "] deg (controller.safety.theta_min_deg, theta_max_deg), got " + in_quotes(row));
      table->tick[table->count] = static_cast<std::uint64_t>(n);
      table->angle_rad[table->count] = deg * kRadPerDeg;
      ++table->count;
      last_ticks = n;
    }
    if (table->count == 0) fail_at(key, v, file + ": no points; expected t_s,angle_deg lines");
    s.reference_table = table;
    s.loop.controller.reference.table = s.reference_table.get();
  }

  // A reference outside the range of motion holds the knee in the range cut
  // for good (issue 20), so it is refused, named by the key that sets it
  // (ControllerConfig::reference_in_range() is the core's backstop; tables
  // are checked point by point in read_table()).
  void check_reference_in_range(const ControllerConfig<double>& c) const {
    const double lo = c.safety.theta_min_rad, hi = c.safety.theta_max_rad;
    const auto inside = [lo, hi](double x) { return x >= lo && x <= hi; };
    const std::string range = "inside the range of motion, controller.safety.theta_min_deg to theta_max_deg";
    switch (c.reference.type) {
      case ReferenceType::ramp_hold:
      case ReferenceType::ramp:
        require_range(inside(0.0), "controller.safety.theta_min_deg",
                      "a range of motion that holds the reference's start at 0 deg (theta_min_deg <= 0 <= theta_max_deg)");
        require_range(inside(c.reference.target_rad), "controller.reference.target_deg", "a target " + range);
        break;
      case ReferenceType::sine: {
        const double a = std::abs(c.reference.amplitude_rad);
        require_range(inside(c.reference.offset_rad - a) && inside(c.reference.offset_rad + a),
                      "controller.reference.amplitude_deg", "offset_deg +- amplitude_deg " + range);
        break;
      }
      case ReferenceType::table: break;
    }
  }

  // controller.open_loop.table_file (issue 21): a header line
  // `t_s,current_mA,tau_motor_Nm`, then one row per step of the protocol
  // (blank lines and # comments allowed, e.g. what a segment is for). Rows
  // hold until the next; every value must already lie within the safety
  // caps, so the supervisor never has to cut a designed protocol.
  void read_open_loop_table(Scenario& s) const {
    namespace fs = std::filesystem;
    const std::string key = "controller.open_loop.table_file";
    const RawValue& v = *find(key);
    const std::string& from = v.file.empty() ? source_ : v.file;
    const fs::path rel(s.open_loop_table_file);
    const std::string file = v.from_override || rel.is_absolute() ? rel.string()
                                                                  : (fs::path(from).parent_path() / rel).lexically_normal().string();
    std::string text;
    try {
      text = read_file(file, limits_);
    } catch (const ConfigError& e) {
      fail_at(key, v, file + ": " + e.problem());
    }
    const SafetyConfig<double>& caps = s.loop.controller.safety;
    const auto shortest = [](double x) {
      char buf[32];
      const auto r = std::to_chars(buf, buf + sizeof buf, x);
      return std::string(buf, r.ptr);
    };
    auto table = std::make_shared<OpenLoopTable<double>>();
    constexpr std::string_view kHeader = "t_s,current_mA,tau_motor_Nm";
    std::size_t line = 0;
    bool header = false;
    double last_ticks = -1.0;
    for (std::size_t at = 0; at < text.size();) {
      const std::size_t end = std::min(text.find('\n', at), text.size());
      std::string_view row = std::string_view(text).substr(at, end - at);
      at = end + 1;
      ++line;
      if (!row.empty() && row.back() == '\r') row.remove_suffix(1);
      while (!row.empty() && (row.front() == ' ' || row.front() == '\t')) row.remove_prefix(1);
      if (row.empty() || row.front() == '#') continue;
      const auto bad = [&](const std::string& problem) {
        fail_at(key, v, file + ":" + std::to_string(line) + ": " + problem);
      };
      if (!header) {
        if (row != kHeader) bad("expected the header " + in_quotes(kHeader) + ", got " + in_quotes(row));
        header = true;
        continue;
      }
      double field[3] = {};
      std::size_t n_fields = 0;
      for (std::string_view rest = row;;) {
        const std::size_t comma = rest.find(',');
        std::string_view x = rest.substr(0, comma);
        while (!x.empty() && x.back() == ' ') x.remove_suffix(1);
        while (!x.empty() && x.front() == ' ') x.remove_prefix(1);
        if (n_fields == 3) bad("expected 3 columns t_s,current_mA,tau_motor_Nm, got more in " + in_quotes(row));
        double out = 0;
        const auto [ptr, ec] = std::from_chars(x.data(), x.data() + x.size(), out);
        if (x.empty() || ec != std::errc{} || ptr != x.data() + x.size())
          bad("expected a number in column " + std::to_string(n_fields + 1) + ", got " + in_quotes(row));
        if (!std::isfinite(out)) bad("expected finite numbers, got " + in_quotes(row));
        field[n_fields++] = out;
        if (comma == std::string_view::npos) break;
        rest.remove_prefix(comma + 1);
      }
      if (n_fields != 3) bad("expected 3 columns t_s,current_mA,tau_motor_Nm, got " + in_quotes(row));
      if (table->count == OpenLoopTable<double>::kCapacity)
        bad("more than " + std::to_string(OpenLoopTable<double>::kCapacity) + " rows");
      const double x = field[0] * s.rate_hz;
      const double n = std::round(x);
      if (!(field[0] >= 0) || n > kMaxTicks) bad("expected a time >= 0 s and at most 2^53 ticks, got " + in_quotes(row));
      if (std::abs(x - n) > kWholeTickTolerance * std::max(1.0, n))
        bad("expected a time that is a whole number of ticks at simulation.rate_hz, got " + in_quotes(row));
      if (!(n > last_ticks)) bad("expected times increasing from row to row, got " + in_quotes(row));
      if (!(field[1] >= 0 && field[1] <= caps.max_current_mA))
        bad("expected a current in [0, controller.safety.max_current_mA = " + shortest(caps.max_current_mA) +
            "] mA, got " + in_quotes(row));
      if (!(std::abs(field[2]) <= caps.max_torque_Nm))
        bad("expected a torque within +-controller.safety.max_torque_Nm = " + shortest(caps.max_torque_Nm) +
            " N m, got " + in_quotes(row));
      table->tick[table->count] = static_cast<std::uint64_t>(n);
      table->current_mA[table->count] = field[1];
      table->motor_torque_Nm[table->count] = field[2];
      ++table->count;
      last_ticks = n;
    }
    if (table->count == 0) fail_at(key, v, file + ": no rows; expected " + std::string(kHeader) + " lines");
    s.open_loop_table = table;
    s.loop.open_loop_table = s.open_loop_table.get();
  }

  // A core validate() result, its field named relative to `section`.
  void check(const ParamError& e, const std::string& section) const {
    if (e.ok()) return;
    std::string path = section + "." + e.field;
    // The core holds radians where the key holds degrees (theta_min_rad <- theta_min_deg).
    if (!schema_.leaf(path)) {
      for (const auto& [rad, deg] : {std::pair{"_rad_s", "_deg_s"}, std::pair{"_rad", "_deg"}}) {
        const std::size_t at = path.rfind(rad);
        if (at != std::string::npos && at + std::string_view(rad).size() == path.size()) {
          path = path.substr(0, at) + deg;
          break;
        }
      }
    }
    const RawValue* v = find(path);
    const std::string problem = std::string("expected ") + e.expected;
    if (v == nullptr) fail(path, 0, problem);
    fail_at(path, *v, problem + ", got " + in_quotes(v->text));
  }

  void require_range(bool ok, const std::string& path, const std::string& expected) const {
    if (ok) return;
    const RawValue* v = find(path);
    if (v == nullptr) fail(path, 0, "expected " + expected);
    fail_at(path, *v, "expected " + expected + ", got " + in_quotes(v->text));
  }

  // seconds at rate_hz as a whole number of ticks.
  [[nodiscard]] std::uint64_t ticks(const std::string& path, double seconds, double rate_hz) const {
    const double x = seconds * rate_hz;
    const double n = std::round(x);
    const bool whole = std::abs(x - n) <= kWholeTickTolerance * std::max(1.0, n);
    require_range(std::isfinite(x) && n <= kMaxTicks, path, "at most 2^53 ticks at simulation.rate_hz");
    std::string rate = find("simulation.rate_hz") ? find("simulation.rate_hz")->text : "the rate";
    require_range(whole, path, "a whole number of ticks at simulation.rate_hz = " + shown(rate) + " Hz");
    return static_cast<std::uint64_t>(n);
  }

  std::string source_;
  LoaderLimits limits_;
  Schema schema_;
  std::map<std::string, RawValue> values_;
  std::vector<std::string> warnings_;
  std::optional<Extends> extends_;
  std::string extends_chain_;  // "a.yaml extends b.yaml", once there is a chain
};

// ---- Walker ------------------------------------------------------------------------------
void Walker::fail(const std::string& key_path, std::size_t line, const std::string& problem) const {
  if (mode_ == Mode::single_value) loader_.fail(override_path_, 0, problem, true);
  loader_.fail(key_path, line, problem);
}

void Walker::fail_not_yaml(std::size_t line, const std::string& problem) const {
  if (mode_ == Mode::single_value) loader_.fail(override_path_, 0, "value is not a YAML scalar: " + problem, true);
  loader_.fail("", line, "not valid YAML: " + problem);
}

void Walker::fail_second_document() const {
  if (mode_ == Mode::single_value)
    loader_.fail(override_path_, 0, "value holds more than one YAML document; expected one value", true);
  loader_.fail("", line_of(second_start_), "holds more than one YAML document (the second starts here); expected one");
}

// What yaml-cpp could not get past: the text at `pos` up to the next blank.
std::string token_at(const std::string& text, int pos) {
  if (pos < 0 || static_cast<std::size_t>(pos) >= text.size()) return "the end of the text";
  const auto start = static_cast<std::size_t>(pos);
  std::size_t end = start;
  while (end < text.size() && end - start < 20 && text[end] != ' ' && text[end] != '\t' && text[end] != '\n' &&
         text[end] != '\r')
    ++end;
  return in_quotes(std::string_view(text).substr(start, std::max<std::size_t>(end - start, 1)));
}

void Walker::run() {
  try {
    std::istringstream in(text_);
    YAML::Parser parser(in);
    while (parser.HandleNextDocument(*this)) {
    }
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp's own guard (its message reads "bad file"); the schema needs 3 levels.
    fail_not_yaml(line_of(e.mark), "nesting deeper than " + std::to_string(e.depth()) + " levels (the schema has 3)");
  } catch (const YAML::Exception& e) {
    fail_not_yaml(line_of(e.mark), shown(e.msg));
  }
  if (documents > 1) fail_second_document();  // a second document that is only a null
  if (documents == 0 && mode_ == Mode::single_value) value.null = true;  // `--set key=`
}

void Walker::OnDocumentStart(const YAML::Mark& mark) {
  ++documents;
  if (documents > 1 && mark.pos == document_start_.pos)
    fail_not_yaml(line_of(mark), "unexpected " + token_at(text_, mark.pos) + " at column " + std::to_string(mark.column + 1));
  if (documents == 2) {
    second_start_ = mark;
    // An explicit `---`: a second document for sure. Otherwise it may be a
    // stuck token (a null document, then another at the same place).
    const auto at = static_cast<std::size_t>(std::max(mark.pos, 0));
    if (text_.compare(at, 3, "---") == 0) fail_second_document();
  }
  if (documents > 2) fail_second_document();
  document_start_ = mark;
  stack_.clear();
  anchors_.clear();  // anchors are per document
  root_done_ = false;
}

void Walker::OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) {
  const auto it = anchors_.find(anchor);
  if (it == anchors_.end()) {
    node(NodeKind::alias, mark, "", "");
    return;
  }
  const Anchored a = it->second;  // a copy: node() may add anchors
  node(a.kind == NodeKind::mapping ? NodeKind::alias_of_mapping : a.kind, mark, a.tag, a.text);
}

void Walker::node(NodeKind kind, const YAML::Mark& mark, const std::string& tag, const std::string& text) {
  if (documents > 1) {
    if (kind != NodeKind::null) fail_second_document();
    return;
  }
  const std::size_t line = line_of(mark);
  if (stack_.empty()) {  // the root
    if (root_done_) return;
    root_done_ = true;
    if (mode_ == Mode::single_value) {
      if (kind != NodeKind::scalar && kind != NodeKind::null) fail("", 0, "expected a single value, got " + describe(kind, text));
      value.null = kind == NodeKind::null;
      value.text = text;
      value.tag = tag;
      value.plain = tag == "?";
      return;
    }
    if (kind == NodeKind::null) {
      root_null = true;
      return;
    }
    if (kind != NodeKind::mapping) fail("", line, "expected a mapping at the top level, got " + describe(kind, text));
    stack_.push_back(Frame{});
    return;
  }
  Frame& f = stack_.back();
  if (f.want_key) {
    if (kind != NodeKind::scalar) fail(f.prefix, line, "expected a key name, got " + describe(kind, text) + " as a key");
    key(f, mark, text);
    return;
  }
  f.want_key = true;
  const std::string path = f.key_path;
  const Schema& schema = loader_.schema();
  if (stack_.size() == 1 && path == kExtendsKey) {
    if (kind != NodeKind::scalar || text.empty())
      fail(path, kind == NodeKind::null ? f.key_line : line,
           "expected the file this one extends, a path relative to it, e.g. paper.yaml; got " + describe(kind, text));
    loader_.set_extends({text, line});
    return;
  }
  if (schema.is_leaf(path)) {
    if (kind != NodeKind::scalar && kind != NodeKind::null)
      fail(path, line, "expected a single value, got " + describe(kind, text));
    RawValue v;
    v.null = kind == NodeKind::null;
    v.text = text;
    v.tag = tag;
    v.plain = tag == "?";
    v.line = v.null ? f.key_line : line;  // a null has no text of its own; yaml-cpp marks the next token
    if (f.key_written != path) v.written_path = f.key_written;
    loader_.set_value(path, std::move(v));
    return;
  }
  if (kind != NodeKind::mapping)
    fail(path, line, "expected a mapping of " + Schema::list(schema.children_of(path)) + ", got " + describe(kind, text));
  Frame child;
  child.prefix = path;
  child.written_prefix = f.key_written;
  stack_.push_back(std::move(child));  // invalidates f
}

void Walker::key(Frame& f, const YAML::Mark& mark, const std::string& name) {
  const std::size_t line = line_of(mark);
  const Schema& schema = loader_.schema();
  if (mode_ == Mode::document && stack_.size() == 1 && name == kExtendsKey) {  // not a schema key: read_chain's
    if (!f.seen.emplace(name, std::pair{line, name}).second) fail(name, line, "duplicate key");
    f.want_key = false;
    f.key_path = f.key_written = name;
    f.key_line = line;
    return;
  }
  const std::string written = f.written_prefix.empty() ? name : f.written_prefix + "." + name;
  const auto [path, alias] = schema.resolve(written);
  const std::string current_name = path.substr(path.rfind('.') == std::string::npos ? 0 : path.rfind('.') + 1);
  if (const auto [pos, inserted] = f.seen.emplace(current_name, std::pair{line, name}); !inserted) {
    const auto& [first_line, first_name] = pos->second;
    std::string problem = "duplicate key (first given at line " + std::to_string(first_line) + ")";
    if (first_name != name)
      problem = "duplicate key (first given at line " + std::to_string(first_line) + " as " + first_name + "; " +
                (first_name == current_name ? name : first_name) + " is a deprecated alias of " + current_name + ")";
    fail(written, line, problem);
  }
  if (!schema.is_leaf(path) && !schema.is_section(path)) fail(written, line, schema.unknown_key_problem(f.prefix, path));
  if (alias != nullptr && written == alias->old_path)
    loader_.warn(written, line, "deprecated alias of " + std::string(alias->new_path), false);
  f.want_key = false;
  f.key_path = path;
  f.key_written = written;
  f.key_line = line;
}

// ---- build ---------------------------------------------------------------------------------
Scenario Loader::build() {
  Scenario s;
  s.source = source_;
  std::map<std::string_view, schema::Value> done;
  for (const Key& k : schema_.keys()) {
    const schema::Value v = read(k, s, done);
    k.store(s, v);
    done[k.path] = v;
  }

  // Derived fields (spec §6): the controller runs at the simulation's rate and
  // its fatigue observer with the plant's RK4 substeps (spec §4 step 6).
  ControllerConfig<double>& c = s.loop.controller;
  c.rate_hz = s.rate_hz;
  c.observer_substeps = s.loop.substeps;
  s.loop.patient_stimulator = s.plant_stimulator;  // the current drives the patient (issue 21)
  c.estimator.enabled = s.loop.fatigue_source == FatigueSource::estimator;  // as ClosedLoop does (controller_for)
  s.loop.duration_ticks = ticks("simulation.duration_s", s.duration_s, s.rate_hz);
  c.scheduler.dwell_ticks = ticks("controller.scheduler.dwell_s", s.scheduler_dwell_s, s.rate_hz);
  c.scheduler.period_ticks = ticks("controller.scheduler.period_s", s.scheduler_period_s, s.rate_hz);
  s.loop.initial_state =
      make_plant_state(s.initial.theta_rad, s.initial.omega_rad_s, s.initial.activation, s.initial.fatigue);
  c.safety.max_torque_rate_Nm_s = s.max_torque_rate_Nm_s.value_or(std::numeric_limits<double>::infinity());
  constexpr double kInf = std::numeric_limits<double>::infinity();
  c.motor_pid.integral_min = s.motor_integral_min.value_or(-kInf);
  c.motor_pid.integral_max = s.motor_integral_max.value_or(kInf);
  c.fes_pid.integral_min = s.fes_integral_min.value_or(-kInf);
  c.fes_pid.integral_max = s.fes_integral_max.value_or(kInf);
  const auto fault_tick = [&](const char* path, const std::optional<double>& seconds) -> std::optional<std::uint64_t> {
    if (!seconds) return std::nullopt;
    return ticks(path, *seconds, s.rate_hz);
  };
  FaultConfig& f = s.faults;
  f.stuck_from_tick = fault_tick("faults.sensor.stuck_from_s", s.fault_s.stuck_from_s);
  f.frozen_from_tick = fault_tick("faults.sensor.frozen_from_s", s.fault_s.frozen_from_s);
  f.dropout_from_tick = fault_tick("faults.sensor.dropout_from_s", s.fault_s.dropout_from_s);
  f.dropout_ticks = ticks("faults.sensor.dropout_s", s.fault_s.dropout_s, s.rate_hz);
  f.spike_tick = fault_tick("faults.sensor.spike_at_s", s.fault_s.spike_at_s);
  f.missed_from_tick = fault_tick("faults.timing.missed_from_s", s.fault_s.missed_from_s);
  f.fes_delay_ticks = ticks("faults.actuator.fes_delay_s", s.fault_s.fes_delay_s, s.rate_hz);
  require_range(f.fes_delay_ticks <= FaultConfig::kMaxDelayTicks, "faults.actuator.fes_delay_s",
                "at most " + std::to_string(FaultConfig::kMaxDelayTicks) + " ticks");
  f.disturbance_from_tick = ticks("faults.disturbance.from_s", s.fault_s.disturbance_from_s, s.rate_hz);
  f.clear_fault_tick = fault_tick("faults.clear_fault_at_s", s.fault_s.clear_fault_at_s);
  f.electrode_error_tick = fault_tick("faults.stimulator.electrode_error_at_s", s.fault_s.electrode_error_at_s);
  f.link_lost_tick = fault_tick("faults.stimulator.link_lost_at_s", s.fault_s.link_lost_at_s);
  c.stimulation.max_current_rate_mA_s = s.max_current_rate_mA_s.value_or(std::numeric_limits<double>::infinity());

  if (!s.reference_table_file.empty()) read_table(s);
  if (!s.open_loop_table_file.empty()) read_open_loop_table(s);

  // Rules of the core's aggregates, each named by its key path.
  const PlantParams<double>& plant = s.loop.plant;
  check(plant.shank.validate(), "plant.shank");
  check(plant.passive.validate(), "plant.passive");
  check(plant.muscle.validate(), "plant.muscle");  // the dynamics' fields sit in plant.muscle too
  check(s.plant_stimulator.validate(), "plant.stimulator");
  check(c.model.shank.validate(), "controller.model.shank");
  check(c.model.passive.validate(), "controller.model.passive");
  check(c.model.muscle.validate(), "controller.model.muscle");
  check(c.stimulator.validate(), "controller.model.stimulator");
  check(c.estimator.validate(), "controller.estimator");
  check(c.reference.validate(), "controller.reference");
  check(c.motor_pid.validate(), "controller.motor_pid");
  check(c.fes_pid.validate(), "controller.fes_pid");
  check(c.scheduler.validate(), "controller.scheduler");
  check(c.observer.validate(), "controller.fatigue_observer");
  check(c.safety.validate(), "controller.safety");
  check(c.stimulation.validate_safety(), "controller.safety");
  check(c.stimulation.validate(c.safety.max_current_mA), "stimulation");
  require_range(c.safety.max_current_mA >= c.stimulator.threshold_current_mA, "controller.safety.max_current_mA",
                "a current >= plant.stimulator.threshold_current_mA");
  check_reference_in_range(c);
  // The core bounds the fault damping with the controller's model J; the
  // simulated patient's J is known here too, and the smaller one decides.
  const double damping_inertia_kgm2 =
      std::min({plant.shank.inertia_kgm2, c.model.shank.inertia_kgm2, kMaxDampingInertia_kgm2});
  require_range(c.safety.fault_damping_Nm_s_rad <= kMaxFaultDampingPerInertiaRate * damping_inertia_kgm2 * c.rate_hz,
                "controller.safety.fault_damping_Nm_s_rad",
                "at most 0.343 x rate_hz x the smaller of plant.shank.inertia_kgm2 and controller.model.shank.inertia_kgm2 "
                "(capped at 2 kg m^2; docs/safety.md)");
  // The core's own precondition of HybridController, kept as a backstop.
  if (const ParamError e = c.validate(); !e.ok()) {
    // The controller-level rules, named by the key that sets them.
    const std::string field = e.field;
    const std::string path = field == "substeps"         ? "simulation.substeps"
                             : field == "rate_hz"        ? "simulation.rate_hz"
                             : field == "max_current_mA" ? "controller.safety.max_current_mA"
                                                         : "controller." + field;
    const RawValue* v = find(path);
    if (v == nullptr) fail(path, 0, std::string("expected ") + e.expected);
    fail_at(path, *v, std::string("expected ") + e.expected + ", got " + in_quotes(v->text));
  }
  s.warnings = warnings_;
  return s;
}

std::string read_file(const std::string& path, const LoaderLimits& limits) {
  TextFile file = read_text_file(path, limits.max_file_bytes, "YAML file", "config file");
  if (!file.problem.empty()) throw ConfigError(path, "", 0, file.problem);
  return std::move(file.text);
}

// The document of `loader`'s file, then the files its `extends:` chain names,
// nearest first. A cycle or a chain longer than kMaxExtendsChain is an error
// at the `extends:` line that closes or overruns it; every error from a file
// up the chain names the chain.
void read_chain(Loader& loader, const std::string& text, std::span<const Key> keys, std::span<const KeyAlias> aliases) {
  namespace fs = std::filesystem;
  loader.read_document(text);
  std::vector<std::string> chain{loader.source()};
  const auto chain_text = [&chain] {
    std::string out;
    for (const std::string& f : chain) out += (out.empty() ? "" : " extends ") + f;
    return out;
  };
  std::optional<Loader::Extends> next = loader.extends();
  while (next) {
    const std::string from = chain.back();  // a copy: chain grows below
    const std::string file = (fs::path(from).parent_path() / next->path).lexically_normal().string();
    const auto fail = [&](const std::string& problem) {
      throw ConfigError(from, kExtendsKey, next->line, problem);
    };
    const bool cycle = std::any_of(chain.begin(), chain.end(), [&file](const std::string& earlier) {
      std::error_code ec;
      return earlier == file || fs::equivalent(earlier, file, ec);
    });
    if (cycle) {
      chain.push_back(file);
      fail("makes a cycle: " + chain_text());
    }
    if (chain.size() >= kMaxExtendsChain) {
      chain.push_back(file);
      fail("a chain of more than " + std::to_string(kMaxExtendsChain) + " files: " + chain_text());
    }
    Loader layer(file, loader.limits(), keys, aliases);
    std::string layer_text;
    try {
      layer_text = read_file(file, loader.limits());
    } catch (const ConfigError& e) {
      fail(in_quotes(next->path) + (file == next->path ? "" : " (" + file + ")") + ": " + e.problem());
    }
    chain.push_back(file);
    try {
      layer.read_document(layer_text);
    } catch (const ConfigError& e) {
      throw ConfigError(e.file(), e.key_path(), e.line(), e.problem() + " (" + chain_text() + ")");
    }
    loader.adopt(layer, chain_text());
    next = layer.extends();
  }
}

// ---- the key reference ------------------------------------------------------------
std::string markdown_cell(std::string_view text) {
  std::string out;
  for (const char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string default_text(const Key& k) {
  const Presence& p = k.presence;
  const auto value = [&k](double v) -> std::string {
    if (k.type == Type::boolean) return v != 0.0 ? "true" : "false";
    if (k.type == Type::text) return std::string("not set");
    return number_text(v);
  };
  switch (p.kind) {
    case Presence::Kind::required: return "required";
    case Presence::Kind::required_if: return "required when " + std::string(p.text) + "; else " + value(p.value);
    case Presence::Kind::off: return "not set (off)";
    case Presence::Kind::same_as: return "same as `" + std::string(p.text) + "`";
    case Presence::Kind::fallback: return k.type == Type::choice ? "`" + std::string(p.text) + "`" : value(p.value);
  }
  return "";
}

std::string type_text(const Key& k) {
  switch (k.type) {
    case Type::number: return k.unit.empty() ? "number" : "number, " + std::string(k.unit);
    case Type::angle: return "number, " + std::string(k.unit) + " (radians inside)";
    case Type::count: return "integer";
    case Type::boolean: return "true or false";
    case Type::text: return "text (a file name)";
    case Type::choice: {
      std::string out = "one of";
      for (std::size_t i = 0; i < k.options.size(); ++i) out += (i == 0 ? " `" : ", `") + std::string(k.options[i].name) + "`";
      return out;
    }
  }
  return "";
}

std::string range_text(const Key& k) {
  if (k.type == Type::boolean || k.type == Type::choice || k.type == Type::text) return "-";
  const std::string r = k.range.text();
  return r.empty() ? "any finite" : r;
}

}  // namespace

std::string schema::Range::text() const {
  const bool low = std::isfinite(min);
  const bool high = std::isfinite(max);
  if (low && high)
    return std::string("in ") + (min_open ? "(" : "[") + number_text(min) + ", " + number_text(max) + (max_open ? ")" : "]");
  if (low) return std::string(min_open ? "> " : ">= ") + number_text(min);
  if (high) return std::string(max_open ? "< " : "<= ") + number_text(max);
  return "";
}

ConfigError::ConfigError(std::string file, std::string key_path, std::size_t line, std::string problem,
                         bool from_override)
    : std::runtime_error(format_line(file, key_path, line, problem, from_override)),
      file_(std::move(file)),
      key_path_(std::move(key_path)),
      line_(line),
      problem_(std::move(problem)) {}

std::optional<Override> parse_override(std::string_view argument) {
  const std::size_t eq = argument.find('=');
  if (eq == std::string_view::npos || eq == 0) return std::nullopt;
  const std::string_view key = argument.substr(0, eq);
  for (const char ch : key) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                    ch == '_' || ch == '.';
    if (!ok) return std::nullopt;
  }
  if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string_view::npos) return std::nullopt;
  return Override{std::string(key), std::string(argument.substr(eq + 1))};
}


Scenario schema::load_with_schema(const std::string& text, const std::string& source_name,
                                  const std::vector<Override>& overrides, std::span<const Key> keys,
                                  std::span<const KeyAlias> aliases, const LoaderLimits& limits) {
  if (text.size() > limits.max_file_bytes)
    throw ConfigError(source_name, "", 0,
                      "is larger than the " + std::to_string(limits.max_file_bytes) + "-byte limit for a config file");
  Loader loader(source_name, limits, keys, aliases);
  read_chain(loader, text, keys, aliases);
  for (const Override& o : overrides) loader.apply(o);
  return loader.build();
}

Scenario load_scenario_text(const std::string& text, const std::string& source_name,
                            const std::vector<Override>& overrides, const LoaderLimits& limits) {
  return schema::load_with_schema(text, source_name, overrides, schema::config_schema(), schema::config_key_aliases(),
                                  limits);
}

Scenario load_scenario(const std::string& path, const std::vector<Override>& overrides, const LoaderLimits& limits) {
  return load_scenario_text(read_file(path, limits), path, overrides, limits);
}

const std::vector<std::string_view>& config_key_paths() {
  static const std::vector<std::string_view> paths = [] {
    std::vector<std::string_view> out;
    for (const Key& k : schema::config_schema()) out.push_back(k.path);
    return out;
  }();
  return paths;
}

std::string config_reference_markdown() {
  std::string out =
      "# knee_sim configuration keys\n"
      "\n"
      "<!-- Generated from the schema table in src/config_loader.cpp by\n"
      "     `knee_sim --print-config-reference > docs/config.md`; do not edit by hand.\n"
      "     The ctest config_reference_doc_up_to_date fails when this file is stale. -->\n"
      "\n"
      "A scenario is one YAML mapping (see `config/paper.yaml`). Every key below is\n"
      "checked: unknown keys, wrong types, non-finite numbers and values out of range\n"
      "are errors, and `knee_sim --set key=value` goes through the same checks. Units\n"
      "are in the key names; angles are given in degrees and used in radians. Rules\n"
      "between keys (a current above the threshold, times that are whole ticks at\n"
      "`simulation.rate_hz`) are checked after the keys and named by key path.\n"
      "\n"
      "A file may begin with `extends: base.yaml` (a path relative to the file):\n"
      "base.yaml is read first and the file lists only its differences\n"
      "(`config/fes_only.yaml`). The nearest file's value of a key wins, `--set`\n"
      "wins over all; chains are at most 8 files, a cycle is an error, and an error\n"
      "in a file up the chain names the chain.\n"
      "\n"
      "| Key | Type, unit | Default | Range | Description |\n"
      "|---|---|---|---|---|\n";
  for (const Key& k : schema::config_schema()) {
    out += "| `" + std::string(k.path) + "` | " + markdown_cell(type_text(k)) + " | " + markdown_cell(default_text(k)) +
           " | " + markdown_cell(range_text(k)) + " | " + markdown_cell(k.description) + " |\n";
  }
  out +=
      "\n"
      "## Deprecated names\n"
      "\n"
      "These still work and print one warning line on stderr each.\n"
      "\n"
      "| Old | Now |\n"
      "|---|---|\n";
  for (const KeyAlias& a : schema::config_key_aliases())
    out += "| `" + std::string(a.old_path) + ".*` | `" + std::string(a.new_path) + ".*` |\n";
  for (const Key& k : schema::config_schema())
    for (const schema::Option& o : k.options)
      if (!o.alias.empty())
        out += "| `" + std::string(k.path) + ": " + std::string(o.alias) + "` | `" + std::string(k.path) + ": " +
               std::string(o.name) + "` |\n";
  return out;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1);
  std::vector<std::size_t> cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitution = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, substitution});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string printable_text(std::string_view text) { return shown(text); }

}  // namespace kneectl
