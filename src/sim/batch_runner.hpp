// The batched simulator (issue 23): runs scenarios with the rk4-adaptive
// integrator in lockstep, one per SIMD lane of the plant kernel
// (batch_lanes.hpp), each lane with its own scalar HybridController, fault
// path, tick counter and substeps. A lane whose run ends (the last tick, or
// a non-finite state) is retired and refilled from the caller's queue at the
// next tick; the other lanes go on untouched. Each tick of each lane follows
// ClosedLoop::run (closed_loop.hpp) step for step: finiteness check,
// controller tick on x_k, record, then the plant advances with the commands
// held. The records a lane produces depend only on its own scenario, never
// on its lane, its neighbours or the kernel's width (tested). Not real-time
// code.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>

#include "config/scenario_config.hpp"
#include "sim/batch_lanes.hpp"
#include "sim/run_scenario.hpp"

namespace kneectl {

// One scenario's run in a lane: what to run and where its records go.
class BatchJob {
 public:
  virtual ~BatchJob() = default;
  // The scenario (its fault path, rate, duration); must outlive the job's run.
  [[nodiscard]] virtual const Scenario& scenario() const noexcept = 0;
  // The loop to run; scenario().loop unless overridden (knee_tune's gains).
  [[nodiscard]] virtual const ClosedLoopConfig<double>& loop() const noexcept { return scenario().loop; }
  // The cap on the substeps per tick (a whole number >= 1); tests lower it
  // to reach the cap on an ordinary scenario.
  [[nodiscard]] virtual double max_substeps() const noexcept { return batch::kMaxAdaptiveSubsteps; }
  // Every tick's record, in order.
  virtual void record(const TickRecord<double>& record) = 0;
  // Once, after the last record. `torque_evaluations`: eqs 1–3 evaluations
  // the plant's integration took (the work figure of docs/performance.md).
  virtual void finish(const RunOutcome& outcome, double torque_evaluations) = 0;
};

// The next job, or nullptr when there is none left.
using NextBatchJob = std::function<std::unique_ptr<BatchJob>()>;

// Runs jobs from `next` until it returns nullptr and every lane is done, on
// the calling thread, `lanes` at a time (0: the kernel's width; at most its
// width). `kernel`: nullptr for batch::default_kernel().
void run_batched(const NextBatchJob& next, std::size_t lanes = 0, const batch::PlantKernel* kernel = nullptr);

// One scenario through the batched simulator, alone in its batch (what
// knee_sim --integrator rk4-adaptive runs: the same bits as a sweep's row).
RunOutcome run_batched_one(const Scenario& scenario, const ClosedLoopConfig<double>& loop, const TickSink& sink,
                           double* torque_evaluations = nullptr);

}  // namespace kneectl
