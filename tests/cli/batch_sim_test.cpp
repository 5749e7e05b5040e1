// The batched simulator and its rk4-adaptive integrator (issue 23,
// docs/performance.md):
// 1. A scenario's every tick record is the same bits whatever its lane, its
//    neighbours, the batch's width, the order of the queue and the SIMD
//    kernel (SSE2 baseline or AVX2).
// 2. A sweep row does not depend on the scenario's lane, batch, job or shard,
//    nor on batching at all (one scenario at a time runs the same kernel).
// 3. Every scenario stays within 1e-6 rad of CVODE on θ over the whole run,
//    with the same mode on every tick: 20 patients drawn from the paper
//    base, a fast-fatiguing one and one whose sensor drops out (a latched
//    safety fault). The reference is --integrator cvode with rtol 1e-12 /
//    atol 1e-14: at its defaults (1e-10 / 1e-12) CVODE is itself 8.1e-6 rad
//    from the converged solution on drawn patient 8 at t = 11.51 s (RK4 with
//    64 substeps and CVODE at 1e-13 / 1e-15 agree there to 2e-8 rad), so the
//    default would test CVODE rather than rk4-adaptive; at 1e-12 / 1e-14 it
//    is within 2.2e-7 rad of that solution and costs about the same.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "sim/batch_runner.hpp"
#include "sim/drawn_cohort.hpp"
#include "sim/sweep.hpp"

namespace {

const std::string kPaper = std::string(KNEECTL_SOURCE_DIR) + "/config/paper.yaml";

const std::string kCohort =
    kneectl::drawn_cohort_sweep(11, 20, 8, 8, "  plant.shank.mass_kg: {normal: {mean: 4.23, sd: 0.5}, min: 3, max: 6}\n");

kneectl::Scenario drawn(const kneectl::SweepBase& base, const kneectl::SweepSpec& spec, std::uint64_t index,
                        const std::vector<kneectl::Override>& extra = {}) {
  const kneectl::ScenarioDraw d = kneectl::draw_scenario(spec, index);
  EXPECT_TRUE(d.failure.empty()) << d.failure;
  std::vector<kneectl::Override> o = base.overrides;
  o.insert(o.end(), d.values.begin(), d.values.end());
  o.insert(o.end(), extra.begin(), extra.end());
  return kneectl::load_scenario_text(base.text, base.path, o);
}

// FNV-1a over the bytes of every record field a CSV row or a metric reads.
struct Digest {
  std::uint64_t h = 1469598103934665603ull;
  std::uint64_t ticks = 0;
  void add(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  void add(double v) { add(&v, sizeof v); }
  void record(const kneectl::TickRecord<double>& r) {
    ++ticks;
    add(&r.tick, sizeof r.tick);
    add(r.t_s);
    for (int i = 0; i < 4; ++i) add(r.state[i]);
    add(r.command.motor_torque_Nm);
    add(r.command.u_fes);
    add(r.command.current_mA);
    add(r.command.fatigue_estimate);
    add(&r.command.mode, sizeof r.command.mode);
    add(&r.command.status, sizeof r.command.status);
    add(&r.command.fault, sizeof r.command.fault);
    add(&r.command.stage, sizeof r.command.stage);
    add(r.command.reference_rad);
    add(r.command.error_rad);
    add(r.command.fatigue_std);
    add(r.command.disturbance_estimate_Nm);
    add(r.torques.gravity_Nm);
    add(r.torques.passive_Nm);
    add(r.torques.fes_Nm);
  }
  bool operator==(const Digest& o) const { return h == o.h && ticks == o.ticks; }
};

class DigestJob final : public kneectl::BatchJob {
 public:
  DigestJob(const kneectl::Scenario& s, Digest& d, double& evaluations) : s_(s), d_(d), evaluations_(evaluations) {}
  const kneectl::Scenario& scenario() const noexcept override { return s_; }
  void record(const kneectl::TickRecord<double>& r) override { d_.record(r); }
  void finish(const kneectl::RunOutcome& o, double evaluations) override {
    EXPECT_EQ(o.result.status, kneectl::RunStatus::completed);
    evaluations_ = evaluations;
  }

 private:
  const kneectl::Scenario& s_;
  Digest& d_;
  double& evaluations_;
};

// Runs `scenarios` in the order `order` through `kernel` with `lanes` lanes.
std::vector<Digest> run_all(const std::vector<kneectl::Scenario>& scenarios, const std::vector<std::size_t>& order,
                            std::size_t lanes, const kneectl::batch::PlantKernel& kernel) {
  std::vector<Digest> out(scenarios.size());
  std::vector<double> evaluations(scenarios.size());
  std::size_t next = 0;
  kneectl::run_batched(
      [&]() -> std::unique_ptr<kneectl::BatchJob> {
        if (next == order.size()) return nullptr;
        const std::size_t i = order[next++];
        return std::make_unique<DigestJob>(scenarios[i], out[i], evaluations[i]);
      },
      lanes, &kernel);
  return out;
}

bool cpu_has_avx2() {
#if defined(__x86_64__)
  return __builtin_cpu_supports("avx2") != 0;
#else
  return false;
#endif
}

TEST(BatchSim, ARecordDoesNotDependOnLaneNeighboursWidthOrKernel) {
  const kneectl::SweepSpec spec = kneectl::load_sweep_text(kCohort, "cohort.yaml");
  const kneectl::SweepBase base = kneectl::load_sweep_base(kPaper, {{"simulation.integrator", "rk4-adaptive"}}, spec);
  // Different lengths, so lanes retire and refill at different ticks; one
  // with a stimulator fault (its controller latches, the run goes on).
  std::vector<kneectl::Scenario> scenarios;
  const char* durations[] = {"12", "7", "15", "9", "11", "5", "13"};
  for (std::uint64_t i = 0; i < 7; ++i)
    scenarios.push_back(drawn(base, spec, i, {{"simulation.duration_s", durations[i]}}));
  scenarios.push_back(drawn(base, spec, 7, {{"simulation.duration_s", "10"},
                                            {"faults.stimulator.electrode_error_at_s", "4"}}));
  const std::size_t n = scenarios.size();
  std::vector<std::size_t> forward(n), backward(n);
  for (std::size_t i = 0; i < n; ++i) forward[i] = backward[n - 1 - i] = i;

  const kneectl::batch::PlantKernel& sse2 = kneectl::batch::sse2_kernel();
  ASSERT_EQ(sse2.width, 2u);
  // Alone: one lane of the baseline kernel.
  std::vector<Digest> alone(n);
  for (std::size_t i = 0; i < n; ++i) alone[i] = run_all(scenarios, {i}, 1, sse2)[i];
  for (std::size_t i = 0; i < n; ++i) EXPECT_GT(alone[i].ticks, 400u);
  std::vector<std::vector<Digest>> runs;
  runs.push_back(run_all(scenarios, forward, 2, sse2));
  runs.push_back(run_all(scenarios, backward, 2, sse2));
  const kneectl::batch::PlantKernel* avx2 = kneectl::batch::avx2_kernel();
  if (avx2 != nullptr && cpu_has_avx2()) {
    ASSERT_EQ(avx2->width, 4u);
    runs.push_back(run_all(scenarios, forward, 4, *avx2));
    runs.push_back(run_all(scenarios, backward, 3, *avx2));
    runs.push_back(run_all(scenarios, {3}, 1, *avx2));
  } else {
    std::printf("no AVX2 kernel or CPU: the AVX2 lanes are not compared here\n");
  }
  for (std::size_t r = 0; r < runs.size(); ++r)
    for (std::size_t i = 0; i < n; ++i) {
      if (runs[r][i].ticks == 0) continue;  // not in that run
      EXPECT_TRUE(runs[r][i] == alone[i]) << "run " << r << ", scenario " << i;
    }
}

std::map<std::uint64_t, std::string> rows_of(const kneectl::SweepBase& base, const kneectl::SweepSpec& spec,
                                             const kneectl::SweepOptions& options) {
  std::map<std::uint64_t, std::string> out;
  kneectl::run_sweep(base, spec, options, [&out](const std::string& row) {
    out[std::stoull(row.substr(0, row.find(',')))] = row;
  });
  return out;
}

TEST(BatchSim, ASweepRowDoesNotDependOnLaneBatchJobOrShard) {
  const kneectl::SweepSpec spec = kneectl::load_sweep_text(
      "seed: 5\nsamples: 7\nparameters:\n"
      "  plant.muscle.fatigue_tau_s: {normal: {mean: 29.17, sd: 8}, min: 8, max: 60}\n"
      "  plant.muscle.c0: {uniform: {min: 70, max: 120}}\n",
      "rows.yaml");
  const kneectl::SweepBase base = kneectl::load_sweep_base(
      kPaper, kneectl::with_sweep_integrator(kneectl::kSweepDefaultIntegrator, {{"simulation.duration_s", "8"}}), spec);
  kneectl::SweepOptions reference;
  reference.batched = false;  // one at a time
  const std::map<std::uint64_t, std::string> expected = rows_of(base, spec, reference);
  ASSERT_EQ(expected.size(), 7u);
  for (const auto& [index, row] : expected) EXPECT_NE(row.find(",completed,"), std::string::npos) << row;
  struct Case {
    unsigned jobs;
    std::size_t lanes;
    std::uint64_t shard_index, shard_count;
  };
  for (const Case c : {Case{1, 0, 0, 1}, Case{2, 1, 0, 1}, Case{3, 2, 0, 1}, Case{1, 0, 1, 2}, Case{2, 0, 2, 3}}) {
    kneectl::SweepOptions o;
    o.jobs = c.jobs;
    o.lanes = c.lanes;
    o.shard_index = c.shard_index;
    o.shard_count = c.shard_count;
    for (const auto& [index, row] : rows_of(base, spec, o))
      EXPECT_EQ(row, expected.at(index)) << "jobs " << c.jobs << ", lanes " << c.lanes << ", shard " << c.shard_index
                                         << "/" << c.shard_count;
  }
}

struct Trace {
  std::vector<double> theta_rad;
  std::vector<int> modes;
  kneectl::RunOutcome outcome;
  int fault = 0;
};

Trace trace(const kneectl::Scenario& s) {
  Trace t;
  t.outcome = kneectl::run_scenario(s, [&t](const kneectl::TickRecord<double>& r) {
    t.theta_rad.push_back(r.state[kneectl::state_index::theta]);
    t.modes.push_back(static_cast<int>(r.command.mode));
    if (t.fault == 0) t.fault = static_cast<int>(r.command.fault);
  });
  return t;
}

TEST(BatchSim, EveryScenarioStaysWithin1e6RadOfCvode) {
  if (!kneectl::cvode_built()) GTEST_SKIP() << "no CVODE in this build";
  const kneectl::SweepSpec spec = kneectl::load_sweep_text(kCohort, "cohort.yaml");
  const kneectl::SweepBase base = kneectl::load_sweep_base(kPaper, {}, spec);
  std::vector<std::vector<kneectl::Override>> patients;
  for (std::uint64_t i = 0; i < 20; ++i) patients.push_back({});
  // Fast fatigue (T_f 8 s, recovery slow), and a sensor dropout at 50 s
  // (NaN angles: the supervisor latches fault 2, the run goes on at 0 output).
  const std::vector<kneectl::Override> fast{{"plant.muscle.fatigue_tau_s", "8"}, {"plant.muscle.recovery_tau_s", "90"}};
  const std::vector<kneectl::Override> faulting{{"faults.sensor.dropout_from_s", "50"}, {"faults.sensor.dropout_s", "0.5"}};
  patients.push_back(fast);
  patients.push_back(faulting);
  double worst = 0.0;
  int faults = 0;
  for (std::size_t i = 0; i < patients.size(); ++i) {
    std::vector<kneectl::Override> adaptive = patients[i];
    adaptive.push_back({"simulation.integrator", "rk4-adaptive"});
    std::vector<kneectl::Override> cvode = patients[i];
    cvode.push_back({"simulation.integrator", "cvode"});
    cvode.push_back({"simulation.cvode.rtol", "1e-12"});
    cvode.push_back({"simulation.cvode.atol", "1e-14"});
    const std::uint64_t index = i % 20;
    const Trace a = trace(drawn(base, spec, index, adaptive));
    const Trace b = trace(drawn(base, spec, index, cvode));
    ASSERT_EQ(a.outcome.result.status, kneectl::RunStatus::completed) << "patient " << i;
    ASSERT_EQ(b.outcome.result.status, kneectl::RunStatus::completed) << "patient " << i << ": "
                                                                       << b.outcome.integrator_failure;
    ASSERT_EQ(a.theta_rad.size(), 10001u);
    ASSERT_EQ(a.theta_rad.size(), b.theta_rad.size());
    EXPECT_EQ(a.modes, b.modes) << "patient " << i << ": the mode sequences differ";
    EXPECT_EQ(a.fault, b.fault) << "patient " << i;
    faults += a.fault != 0 ? 1 : 0;
    double d = 0.0;
    for (std::size_t k = 0; k < a.theta_rad.size(); ++k) d = std::max(d, std::abs(a.theta_rad[k] - b.theta_rad[k]));
    std::printf("patient %2zu: max|theta - theta_cvode| %.3e rad%s\n", i, d, a.fault != 0 ? " (faulted)" : "");
    EXPECT_LE(d, 1e-6) << "patient " << i;
    worst = std::max(worst, d);
  }
  EXPECT_EQ(faults, 1);  // the dropout patient, and only it, faulted
  RecordProperty("worst_abs_dtheta_rad", std::to_string(worst));
}

// A tick still over tolerance at the substep cap is not accepted silently:
// the scenario stops there as integrator_failed, with the reason, in the
// batched runner (knee_sim's path) and in a sweep's row. A stiff patient
// (T_a = 0.1 ms: RK4 needs h well below T_a, and the cap of 64 gives
// 0.16 ms) reaches the default cap; with the cap lowered to 1 (the test-only
// BatchJob::max_substeps) the paper patient reaches it on an ordinary tick,
// and every tick before it is the same as in the uncapped run.
class CappedJob final : public kneectl::BatchJob {
 public:
  CappedJob(const kneectl::Scenario& s, double cap, Digest& d, kneectl::RunOutcome& o,
            std::uint64_t ticks = UINT64_MAX)
      : s_(s), cap_(cap), d_(d), o_(o), ticks_(ticks) {}
  const kneectl::Scenario& scenario() const noexcept override { return s_; }
  double max_substeps() const noexcept override { return cap_; }
  void record(const kneectl::TickRecord<double>& r) override {
    if (r.tick < ticks_) d_.record(r);  // the first `ticks` records only
  }
  void finish(const kneectl::RunOutcome& o, double /*evaluations*/) override { o_ = o; }

 private:
  const kneectl::Scenario& s_;
  double cap_;
  Digest& d_;
  kneectl::RunOutcome& o_;
  std::uint64_t ticks_;
};

TEST(BatchSim, ATickOverToleranceAtTheCapFailsTheScenario) {
  const std::vector<kneectl::Override> stiff{{"simulation.integrator", "rk4-adaptive"},
                                             {"simulation.duration_s", "1"},
                                             {"plant.muscle.activation_tau_s", "1e-4"},
                                             {"controller.model.muscle.activation_tau_s", "0.26"}};
  const kneectl::Scenario s = kneectl::load_scenario(kPaper, stiff);
  const kneectl::RunOutcome o = kneectl::run_scenario(s, [](const kneectl::TickRecord<double>&) {});
  EXPECT_EQ(o.result.status, kneectl::RunStatus::integrator_failed);
  EXPECT_GT(o.result.failed_tick, 0u);
  EXPECT_EQ(o.result.ticks_recorded, o.result.failed_tick);
  EXPECT_NE(o.integrator_failure.find("cap of 64 substeps"), std::string::npos) << o.integrator_failure;

  const kneectl::SweepSpec spec = kneectl::load_sweep_text(
      "seed: 1\nsamples: 1\nparameters:\n  controller.scheduler.fatigue_threshold: {grid: [0.9]}\n", "stiff.yaml");
  std::vector<kneectl::Override> base_overrides(stiff.begin() + 1, stiff.end());
  const kneectl::SweepBase base =
      kneectl::load_sweep_base(kPaper, kneectl::with_sweep_integrator("rk4-adaptive", base_overrides), spec);
  const std::map<std::uint64_t, std::string> rows = rows_of(base, spec, kneectl::SweepOptions{});
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NE(rows.at(0).find(",integrator_failed,"), std::string::npos) << rows.at(0);
  EXPECT_NE(rows.at(0).find("cap of 64 substeps"), std::string::npos) << rows.at(0);

  // The paper patient, 3 s, with the cap at 1 and at the default.
  const kneectl::Scenario paper =
      kneectl::load_scenario(kPaper, {{"simulation.integrator", "rk4-adaptive"}, {"simulation.duration_s", "3"}});
  Digest capped_digest, free_digest;
  kneectl::RunOutcome capped, free_run;
  bool given = false;
  kneectl::run_batched([&]() -> std::unique_ptr<kneectl::BatchJob> {
    if (given) return nullptr;
    given = true;
    return std::make_unique<CappedJob>(paper, 1.0, capped_digest, capped);
  });
  ASSERT_EQ(capped.result.status, kneectl::RunStatus::integrator_failed);
  EXPECT_NE(capped.integrator_failure.find("cap of 1 substeps"), std::string::npos) << capped.integrator_failure;
  const std::uint64_t failed = capped.result.failed_tick;
  EXPECT_GT(failed, 0u);
  EXPECT_EQ(capped.result.ticks_recorded, failed);
  // The uncapped run, cut at the same tick: the same records up to there.
  given = false;
  kneectl::run_batched([&]() -> std::unique_ptr<kneectl::BatchJob> {
    if (given) return nullptr;
    given = true;
    return std::make_unique<CappedJob>(paper, kneectl::batch::kMaxAdaptiveSubsteps, free_digest, free_run, failed);
  });
  EXPECT_EQ(free_run.result.status, kneectl::RunStatus::completed);
  EXPECT_EQ(free_run.result.ticks_recorded, 301u);
  EXPECT_TRUE(free_digest == capped_digest);

  // Side by side in one batch: the capped lane retires and the ordinary lane
  // beside it runs on, record for record as it does alone.
  Digest alone_digest, side_capped_digest, side_free_digest;
  kneectl::RunOutcome alone, side_capped, side_free;
  int handed = 0;
  kneectl::run_batched([&]() -> std::unique_ptr<kneectl::BatchJob> {
    if (handed++ > 0) return nullptr;
    return std::make_unique<CappedJob>(paper, kneectl::batch::kMaxAdaptiveSubsteps, alone_digest, alone);
  });
  handed = 0;
  kneectl::run_batched([&]() -> std::unique_ptr<kneectl::BatchJob> {
    switch (handed++) {
      case 0: return std::make_unique<CappedJob>(paper, 1.0, side_capped_digest, side_capped);
      case 1: return std::make_unique<CappedJob>(paper, kneectl::batch::kMaxAdaptiveSubsteps, side_free_digest, side_free);
      default: return nullptr;
    }
  });
  EXPECT_EQ(side_capped.result.status, kneectl::RunStatus::integrator_failed);
  EXPECT_EQ(side_capped.result.failed_tick, failed);
  EXPECT_TRUE(side_capped_digest == capped_digest);
  EXPECT_EQ(side_free.result.status, kneectl::RunStatus::completed);
  EXPECT_EQ(side_free.result.ticks_recorded, 301u);
  EXPECT_TRUE(side_free_digest == alone_digest);
}

}  // namespace
