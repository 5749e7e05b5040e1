// advance() must not allocate (CONTRIBUTING.md §3: configure, then tick). SUNDIALS
// allocates with C malloc, which a counting operator new would not see, so
// this program interposes glibc's malloc family and counts every call made
// while the 100 s paper scenario runs through CvodeStepper, including a
// failing advance. Not built with sanitizers (they interpose malloc too).
// Not covered: posix_memalign/aligned_alloc (neither SUNDIALS' serial vector,
// dense matrix and CVODE nor fixed-size Eigen use them).
#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstdlib>

#include "sim/cvode_stepper.hpp"
#include "kneectl/closed_loop.hpp"

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void __libc_free(void* ptr);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void count() noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) noexcept {
  count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* ptr, std::size_t size) noexcept {
  count();
  return __libc_realloc(ptr, size);
}
void free(void* ptr) noexcept { __libc_free(ptr); }
}

int main() {
  const kneectl::ClosedLoopConfig<double> cfg{};
  kneectl::ClosedLoop<double> loop(cfg);
  kneectl::CvodeStepper stepper;  // allocates: configuration time
  const long after_construction = g_allocations.load();

  g_counting = true;
  const kneectl::RunResult r = loop.run(stepper, [](const kneectl::TickRecord<double>&) noexcept {});
  g_counting = false;
  const long during_run = g_allocations.load() - after_construction;

  // The failure path of advance() too (the message is formatted later, by error_message()).
  kneectl::CvodeStepper failing(1e-10, 1e-12, 1L);
  kneectl::PlantState<double> x = cfg.initial_state;
  g_counting = true;
  const bool ok = failing.advance(loop.plant(), x, {0.0, 1.0}, 0.01);
  g_counting = false;
  const long during_failure = g_allocations.load() - after_construction - during_run;

  std::printf("cvode_no_alloc: %llu ticks, %ld allocations during the run, %ld in a failing advance\n",
              static_cast<unsigned long long>(r.ticks_recorded), during_run, during_failure);
  if (r.status != kneectl::RunStatus::completed || r.ticks_recorded != cfg.duration_ticks + 1) {
    std::fprintf(stderr, "cvode_no_alloc: the run did not complete\n");
    return 1;
  }
  if (ok) {
    std::fprintf(stderr, "cvode_no_alloc: max_steps 1 did not fail\n");
    return 1;
  }
  return during_run == 0 && during_failure == 0 ? 0 : 1;
}
