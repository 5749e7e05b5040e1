// Explicit instantiation of every core template for float and double. This
// file and one file per public header are compiled with -fno-exceptions
// -fno-rtti (see CMakeLists.txt), as firmware builds them.
#include "kneectl/core.hpp"
#include "kneectl/fatigue_estimator_fast.hpp"

template class kneectl::KneePlant<float>;
template class kneectl::KneePlant<double>;
template class kneectl::Pid<float>;
template class kneectl::Pid<double>;
template class kneectl::PdtScheduler<float>;
template class kneectl::PdtScheduler<double>;
template class kneectl::FatigueObserver<float>;
template class kneectl::FatigueObserver<double>;
template class kneectl::FatigueEstimator<float>;
template class kneectl::FatigueEstimator<double>;
template class kneectl::FastFatigueEstimator<float>;
template class kneectl::FastFatigueEstimator<double>;
template class kneectl::HybridController<float>;
template class kneectl::HybridController<double>;
template class kneectl::ClosedLoop<float>;
template class kneectl::ClosedLoop<double>;
template struct kneectl::ControllerConfig<float>;
template struct kneectl::ControllerConfig<double>;

// ClosedLoop::run is a member template; instantiate it with a trivial sink.
namespace {
struct NullSink {
  template <typename Record>
  void operator()(const Record&) const noexcept {}
};
}  // namespace
template kneectl::RunResult kneectl::ClosedLoop<float>::run<NullSink>(NullSink&&) noexcept;
template kneectl::RunResult kneectl::ClosedLoop<double>::run<NullSink>(NullSink&&) noexcept;
