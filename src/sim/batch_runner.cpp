#include "sim/batch_runner.hpp"

#include <algorithm>
#include <array>
#include <optional>
#include <string>
#include <variant>

namespace kneectl {

namespace {

using batch::PlantLanes;

using LanePath = std::variant<PerfectPath<double>, FaultInjector>;

struct Lane {
  std::unique_ptr<BatchJob> job;
  const ClosedLoopConfig<double>* config = nullptr;
  std::optional<HybridController<double>> controller;
  std::optional<LanePath> path;
  std::uint64_t k = 0;
  std::uint32_t missed_ticks = 0;
  Command<double> cmd{};
  RunResult result{};
};

// PlantParams<double> is 20 doubles, all of which the list derives its lanes
// from: a new field must enter KNEECTL_BATCH_PARAM_FIELDS (or be shown unused).
static_assert(sizeof(PlantParams<double>) == 20 * sizeof(double), "PlantParams changed: update KNEECTL_BATCH_PARAM_FIELDS");

void set_params(PlantLanes& s, std::size_t i, const PlantParams<double>& p) noexcept {
  const MuscleRateConstants<double> m = MuscleRateConstants<double>::from(p.muscle.dynamics);
#define KNEECTL_BATCH_STORE(lane, member, source) s.lane[i] = source;
  KNEECTL_BATCH_PARAM_FIELDS(KNEECTL_BATCH_STORE)
#undef KNEECTL_BATCH_STORE
}

void set_state(PlantLanes& s, std::size_t i, const PlantState<double>& x) noexcept {
  s.theta_rad[i] = x[state_index::theta];
  s.omega_rad_s[i] = x[state_index::omega];
  s.activation[i] = x[state_index::activation];
  s.fatigue_deficit[i] = x[state_index::fatigue_deficit];
}

// An empty lane: the default plant at rest, not integrated.
void clear_lane(PlantLanes& s, std::size_t i) noexcept {
  set_params(s, i, PlantParams<double>{});
  set_state(s, i, make_plant_state(0.0, 0.0, 0.0, 1.0));
  s.motor_torque_Nm[i] = 0.0;
  s.u_fes[i] = 0.0;
  s.substeps[i] = batch::kMinAdaptiveSubsteps;
  s.torque_evaluations[i] = 0.0;
  s.max_substeps[i] = batch::kMaxAdaptiveSubsteps;
  s.capped[i] = 0.0;
  s.dt_s[i] = 0.01;
  s.active[i] = 0.0;
}

void fill_lane(PlantLanes& s, std::size_t i, Lane& lane, std::unique_ptr<BatchJob> job) {
  lane.job = std::move(job);
  const Scenario& scenario = lane.job->scenario();
  lane.config = &lane.job->loop();
  const ClosedLoopConfig<double>& c = *lane.config;
  lane.controller.emplace(controller_for(c.controller, c.fatigue_source));
  lane.controller->power_on_reset();  // a new run, as ClosedLoop::run
  if (scenario.has_faults())
    lane.path.emplace(std::in_place_type<FaultInjector>, scenario.faults);
  else
    lane.path.emplace(std::in_place_type<PerfectPath<double>>);
  lane.k = 0;
  lane.missed_ticks = 0;
  lane.cmd = Command<double>{};
  lane.result = RunResult{};
  set_params(s, i, c.plant);
  set_state(s, i, c.initial_state);
  s.max_substeps[i] = lane.job->max_substeps();
  s.substeps[i] = batch::kMinAdaptiveSubsteps;  // the error control finds its level from the first tick
  s.torque_evaluations[i] = 0.0;
  s.capped[i] = 0.0;
  s.dt_s[i] = 1.0 / c.controller.rate_hz;
}

// Tick k of one lane up to the plant's advance, as ClosedLoop::run. Returns
// false when the lane's run has ended (the job is finished).
template <typename Path>
bool lane_tick(PlantLanes& s, std::size_t i, Lane& lane, Path& path) {
  const ClosedLoopConfig<double>& c = *lane.config;
  HybridController<double>& controller = *lane.controller;
  const std::uint64_t k = lane.k;
  PlantState<double> x;
  x << s.theta_rad[i], s.omega_rad_s[i], s.activation[i], s.fatigue_deficit[i];
  if (!x.allFinite()) {
    lane.result.status = RunStatus::non_finite_state;
    lane.result.failed_tick = k;
    return false;
  }
  // A tick the error control accepted over tolerance at its cap: the run
  // stops here rather than go on with an uncontrolled error.
  if (s.capped[i] != 0.0) {
    lane.result.status = RunStatus::integrator_failed;
    lane.result.failed_tick = k;
    return false;
  }
  const PlantInput<double> u = closed_loop_tick(c, controller, path, k, x, lane.cmd, lane.missed_ticks);
  s.motor_torque_Nm[i] = u.motor_torque_Nm;
  s.u_fes[i] = u.u_fes;
  lane.job->record(TickRecord<double>{k, static_cast<double>(k) / c.controller.rate_hz, x, lane.cmd,
                                      TorqueBreakdown<double>{s.gravity_Nm[i], s.passive_Nm[i], s.fes_Nm[i]}});
  ++lane.result.ticks_recorded;
  return k != c.duration_ticks;
}

}  // namespace

void run_batched(const NextBatchJob& next, std::size_t lanes, const batch::PlantKernel* kernel) {
  const batch::PlantKernel& kern = kernel != nullptr ? *kernel : batch::default_kernel();
  const std::size_t n = lanes == 0 ? kern.width : std::min(lanes, kern.width);
  PlantLanes s;
  for (std::size_t i = 0; i < batch::kMaxLanes; ++i) clear_lane(s, i);
  std::array<Lane, batch::kMaxLanes> lane;
  bool more = true;
  for (;;) {
    bool filled = false;
    for (std::size_t i = 0; i < n && more; ++i) {
      if (lane[i].job) continue;
      std::unique_ptr<BatchJob> job = next();
      if (!job) {
        more = false;
        break;
      }
      fill_lane(s, i, lane[i], std::move(job));
      filled = true;
    }
    // The torques at the new lanes' initial states (the others' are
    // recomputed from the same state: the same bits).
    if (filled) kern.prime(s);
    bool any = false;
    for (std::size_t i = 0; i < n; ++i) {
      Lane& l = lane[i];
      if (!l.job) continue;
      const bool goes_on = std::visit([&](auto& path) { return lane_tick(s, i, l, path); }, *l.path);
      if (goes_on) {
        s.active[i] = 1.0;
        any = true;
        continue;
      }
      const double evaluations = s.torque_evaluations[i];
      RunOutcome outcome;
      outcome.result = l.result;
      if (l.result.status == RunStatus::integrator_failed)
        outcome.integrator_failure = "the error is still over the tolerance at the cap of " +
                                     std::to_string(static_cast<int>(s.max_substeps[i])) + " substeps";
      std::unique_ptr<BatchJob> done = std::move(l.job);
      l = Lane{};
      clear_lane(s, i);
      done->finish(outcome, evaluations);
    }
    if (any) {
      kern.advance(s);
      for (std::size_t i = 0; i < n; ++i)
        if (lane[i].job) ++lane[i].k;
    } else if (!more) {
      return;
    }
  }
}

namespace {

class SingleJob final : public BatchJob {
 public:
  SingleJob(const Scenario& scenario, const ClosedLoopConfig<double>& loop, const TickSink& sink, RunOutcome& outcome,
            double& evaluations)
      : scenario_(scenario), loop_(loop), sink_(sink), outcome_(outcome), evaluations_(evaluations) {}
  const Scenario& scenario() const noexcept override { return scenario_; }
  const ClosedLoopConfig<double>& loop() const noexcept override { return loop_; }
  void record(const TickRecord<double>& record) override { sink_(record); }
  void finish(const RunOutcome& outcome, double torque_evaluations) override {
    outcome_ = outcome;
    evaluations_ = torque_evaluations;
  }

 private:
  const Scenario& scenario_;
  const ClosedLoopConfig<double>& loop_;
  const TickSink& sink_;
  RunOutcome& outcome_;
  double& evaluations_;
};

}  // namespace

RunOutcome run_batched_one(const Scenario& scenario, const ClosedLoopConfig<double>& loop, const TickSink& sink,
                           double* torque_evaluations) {
  RunOutcome outcome;
  double evaluations = 0.0;
  bool given = false;
  run_batched([&]() -> std::unique_ptr<BatchJob> {
    if (given) return nullptr;
    given = true;
    return std::make_unique<SingleJob>(scenario, loop, sink, outcome, evaluations);
  });
  if (torque_evaluations != nullptr) *torque_evaluations = evaluations;
  return outcome;
}

}  // namespace kneectl
