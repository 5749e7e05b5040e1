// Real-time discipline (CONTRIBUTING.md §3–4): the controller tick and the closed
// loop never touch the heap. Every global operator new of this executable is
// replaced by one that counts while a window is open.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <type_traits>

#include "kneectl/closed_loop.hpp"

namespace {
std::atomic<bool> counting{false};
std::atomic<std::uint64_t> allocations{0};

void* counted_alloc(std::size_t size, std::size_t alignment) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  void* p = alignment > alignof(std::max_align_t) ? std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment)
                                                  : std::malloc(size);
  return p;
}
}  // namespace

void* operator new(std::size_t size) {
  if (void* p = counted_alloc(size, 0)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return counted_alloc(size, 0); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return counted_alloc(size, 0); }
void* operator new(std::size_t size, std::align_val_t al) {
  if (void* p = counted_alloc(size, static_cast<std::size_t>(al))) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t al) { return operator new(size, al); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace {

struct AllocationWindow {
  AllocationWindow() {
    allocations = 0;
    counting = true;
  }
  ~AllocationWindow() { counting = false; }
  [[nodiscard]] std::uint64_t count() const { return allocations.load(); }
};

TEST(RealTime, TheCounterSeesAnAllocation) {
  // Proves the window works, so zero below means zero.
  AllocationWindow window;
  auto* volatile p = new int(3);
  delete p;
  EXPECT_EQ(window.count(), 1u);
}

template <typename Scalar>
void million_controller_ticks() {
  kneectl::HybridController<Scalar> ctrl(kneectl::ControllerConfig<Scalar>{});
  Scalar theta(0), sum(0);
  AllocationWindow window;
  for (std::uint32_t k = 0; k < 1'000'000u; ++k) {
    // A slow sweep so every mode and the clamp are exercised.
    const auto cmd = ctrl.tick(theta);
    theta = Scalar(1.0) * static_cast<Scalar>(k % 6000u) / Scalar(6000);
    sum += cmd.motor_torque_Nm + cmd.u_fes;
  }
  EXPECT_EQ(window.count(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(RealTime, MillionControllerTicksAllocateNothingDouble) { million_controller_ticks<double>(); }
TEST(RealTime, MillionControllerTicksAllocateNothingFloat) { million_controller_ticks<float>(); }

template <typename Scalar>
void closed_loop_ticks() {
  kneectl::ClosedLoopConfig<Scalar> cfg{};
  cfg.duration_ticks = 100'000;  // 1000 s: every kind of stage many times
  kneectl::ClosedLoop<Scalar> loop(cfg);
  std::uint64_t rows = 0;
  AllocationWindow window;
  const auto result = loop.run([&](const kneectl::TickRecord<Scalar>&) { ++rows; });
  EXPECT_EQ(window.count(), 0u);
  EXPECT_EQ(result.status, kneectl::RunStatus::completed);
  EXPECT_EQ(rows, 100'001u);
}

// The same with a blended hand-over and the feed-forward (issue 12).
template <typename Scalar>
void blended_closed_loop_ticks() {
  kneectl::ClosedLoopConfig<Scalar> cfg{};
  cfg.duration_ticks = 100'000;
  cfg.controller.handover.type = kneectl::HandoverType::blend;
  cfg.controller.handover.preactivate_s = Scalar(0.5);
  cfg.controller.handover.fade_s = Scalar(0.5);
  cfg.controller.handover.feedforward = true;
  kneectl::ClosedLoop<Scalar> loop(cfg);
  std::uint64_t rows = 0, blending = 0;
  AllocationWindow window;
  const auto result = loop.run([&](const kneectl::TickRecord<Scalar>& r) {
    ++rows;
    if (r.command.status & kneectl::status::handover) ++blending;
  });
  EXPECT_EQ(window.count(), 0u);
  EXPECT_EQ(result.status, kneectl::RunStatus::completed);
  EXPECT_EQ(rows, 100'001u);
  EXPECT_GT(blending, 0u);
}

// The same with the fatigue estimator (issue 15) and the blend, which uses its strength.
template <typename Scalar>
void estimator_closed_loop_ticks() {
  kneectl::ClosedLoopConfig<Scalar> cfg{};
  cfg.duration_ticks = 100'000;
  cfg.fatigue_source = kneectl::FatigueSource::estimator;
  cfg.controller.handover.type = kneectl::HandoverType::blend;
  cfg.controller.handover.fade_s = Scalar(0.5);
  cfg.controller.handover.feedforward = true;
  cfg.plant.muscle.dynamics.fatigue_tau_s = Scalar(18);  // a patient unlike the model, so the filter corrects
  kneectl::ClosedLoop<Scalar> loop(cfg);
  std::uint64_t rows = 0;
  Scalar std_sum(0);
  AllocationWindow window;
  const auto result = loop.run([&](const kneectl::TickRecord<Scalar>& r) {
    ++rows;
    std_sum += r.command.fatigue_std;
  });
  EXPECT_EQ(window.count(), 0u);
  EXPECT_EQ(result.status, kneectl::RunStatus::completed);
  EXPECT_EQ(rows, 100'001u);
  EXPECT_TRUE(std::isfinite(std_sum));
}

TEST(RealTime, EstimatorClosedLoopTicksAllocateNothingDouble) { estimator_closed_loop_ticks<double>(); }
TEST(RealTime, EstimatorClosedLoopTicksAllocateNothingFloat) { estimator_closed_loop_ticks<float>(); }

TEST(RealTime, BlendedHandoverClosedLoopTicksAllocateNothingDouble) { blended_closed_loop_ticks<double>(); }
TEST(RealTime, BlendedHandoverClosedLoopTicksAllocateNothingFloat) { blended_closed_loop_ticks<float>(); }

TEST(RealTime, HundredThousandClosedLoopTicksAllocateNothingDouble) { closed_loop_ticks<double>(); }
TEST(RealTime, HundredThousandClosedLoopTicksAllocateNothingFloat) { closed_loop_ticks<float>(); }

// The tick is noexcept and the state is plain data a caller can copy.
static_assert(noexcept(std::declval<kneectl::HybridController<float>&>().tick(0.0f)));
static_assert(noexcept(std::declval<kneectl::HybridController<double>&>().tick(0.0, 1.0)));
static_assert(std::is_trivially_copyable_v<kneectl::ControllerState<float>>);
static_assert(std::is_trivially_copyable_v<kneectl::Command<double>>);
static_assert(noexcept(std::declval<kneectl::ClosedLoop<double>&>().run([](const kneectl::TickRecord<double>&) {})));

TEST(RealTime, TicksAreDeterministic) {
  // Same inputs, same bits: nothing reads a clock or hidden state.
  kneectl::ClosedLoopConfig<double> cfg{};
  cfg.duration_ticks = 4000;
  std::vector<double> first, second;
  kneectl::ClosedLoop<double> a(cfg);
  a.run([&](const kneectl::TickRecord<double>& r) { first.push_back(r.state[0] + r.command.motor_torque_Nm); });
  kneectl::ClosedLoop<double> b(cfg);
  b.run([&](const kneectl::TickRecord<double>& r) { second.push_back(r.state[0] + r.command.motor_torque_Nm); });
  a.run([&](const kneectl::TickRecord<double>& r) { second.push_back(r.state[0] + r.command.motor_torque_Nm); });
  ASSERT_EQ(second.size(), 2 * first.size());
  for (std::size_t i = 0; i < first.size(); ++i) {
    ASSERT_EQ(first[i], second[i]) << i;
    ASSERT_EQ(first[i], second[first.size() + i]) << i;  // a rerun of the same object starts afresh
  }
}

TEST(RealTime, ControllerStateCanBeSnapshotAndRestored) {
  kneectl::HybridController<double> ctrl(kneectl::ControllerConfig<double>{});
  for (int k = 0; k < 2500; ++k) static_cast<void>(ctrl.tick(0.9));
  const auto snapshot = ctrl.state();
  const auto expected = ctrl.tick(1.0);
  ctrl.restore(snapshot);
  const auto again = ctrl.tick(1.0);
  EXPECT_EQ(again.u_fes, expected.u_fes);
  EXPECT_EQ(again.motor_torque_Nm, expected.motor_torque_Nm);
  EXPECT_EQ(again.tick, expected.tick);
}

TEST(RealTime, NonFiniteMeasurementTurnsBothActuatorsOffAndIsFlagged) {
  kneectl::HybridController<double> ctrl(kneectl::ControllerConfig<double>{});
  static_cast<void>(ctrl.tick(0.1));
  const auto cmd = ctrl.tick(std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(cmd.status & kneectl::status::measurement_not_finite);
  EXPECT_EQ(cmd.u_fes, 0.0);
  EXPECT_EQ(cmd.motor_torque_Nm, 0.0);
  EXPECT_EQ(cmd.current_mA, 0.0);
  // The integrators were not poisoned: the next good sample gives a finite command.
  const auto next = ctrl.tick(0.12);
  EXPECT_TRUE(std::isfinite(next.u_fes));
  EXPECT_EQ(next.status & kneectl::status::measurement_not_finite, 0u);
}

}  // namespace
