// The Python module kneectl._kneectl (docs/python.md): simulate() runs one
// scenario as knee_sim does and returns its columns as numpy arrays,
// Controller wraps HybridController<double> tick by tick, run_sweep() runs a
// sweep as knee_sweep does. simulate and run_sweep release the GIL while
// they load and run. Not real-time code.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "config/config_loader.hpp"
#include "sim/csv_writer.hpp"
#include "kneectl/closed_loop.hpp"
#include "sim/run_metrics.hpp"
#include "sim/run_scenario.hpp"
#include "config/scenario_config.hpp"
#include "sim/sweep.hpp"
#if defined(KNEECTL_HAVE_FIT)
#include "sim/fit.hpp"
#endif

namespace py = pybind11;

namespace {

// {key: value} as --set arguments, in the dict's order. Floats go as repr()
// (the shortest text that reads back to the same double), bools as true/false.
std::vector<kneectl::Override> overrides_of(const py::dict& overrides) {
  std::vector<kneectl::Override> out;
  for (const auto& [k, v] : overrides) {
    std::string value;
    if (py::isinstance<py::bool_>(v)) value = v.cast<bool>() ? "true" : "false";
    else if (py::isinstance<py::float_>(v)) value = py::repr(v).cast<std::string>();
    else value = py::str(v).cast<std::string>();
    out.push_back({py::str(k).cast<std::string>(), value});
  }
  return out;
}

py::dict summary_dict(const kneectl::RunSummary& s) {
  py::dict d;
  for (const kneectl::SummaryFigure& f : kneectl::summary_figures()) {
    if (f.whole != nullptr) d[py::str(f.name.data(), f.name.size())] = s.*f.whole;
    else d[py::str(f.name.data(), f.name.size())] = s.*f.value;
  }
  py::list switches;
  for (const kneectl::ModeSwitch& w : s.switches)
    switches.append(py::make_tuple(w.tick, w.t_s, kneectl::direction_name(w)));
  d["switches"] = switches;
  return d;
}

struct SimulationOutput {
  std::vector<kneectl::CsvRow> rows;
  std::vector<double> theta_rad;
  kneectl::RunSummary summary;
  kneectl::RunResult result;
  std::string integrator_failure;
  std::vector<std::string> warnings;
};

template <typename T, typename F>
py::array_t<T> column(const std::vector<kneectl::CsvRow>& rows, F field) {
  py::array_t<T> a(static_cast<py::ssize_t>(rows.size()));
  auto v = a.template mutable_unchecked<1>();
  for (std::size_t i = 0; i < rows.size(); ++i) v(static_cast<py::ssize_t>(i)) = static_cast<T>(field(rows[i]));
  return a;
}

py::dict simulate(const std::string& config_path, const py::dict& overrides_dict, const std::string& integrator,
                  std::uint64_t decimate) {
  if (decimate == 0) throw py::value_error("decimate: expected a whole number >= 1");
  std::vector<kneectl::Override> overrides = overrides_of(overrides_dict);
  if (integrator != "rk4" && integrator != "cvode")
    throw py::value_error("integrator: expected \"rk4\" or \"cvode\", got \"" + integrator + "\"");
  overrides.push_back({"simulation.integrator", integrator});
  SimulationOutput out;
  {
    py::gil_scoped_release release;
    const kneectl::Scenario s = kneectl::load_scenario(config_path, overrides);
    out.warnings = s.warnings;
    kneectl::RunMetrics metrics({s.reference_settled_s(), 30.0});
    out.rows.reserve(static_cast<std::size_t>(s.loop.duration_ticks / decimate + 2));
    if (s.integrator == kneectl::Integrator::cvode && !kneectl::cvode_built())
      throw std::runtime_error("the cvode integrator is not built into this module");
    const std::uint64_t last = s.loop.duration_ticks;
    const kneectl::RunOutcome outcome = kneectl::run_scenario(s, [&](const kneectl::TickRecord<double>& record) {
      const kneectl::CsvRow row = kneectl::make_csv_row(record);
      metrics.add(row, record.tick, (record.command.status & kneectl::status::mode_changed) != 0);
      if (record.tick % decimate != 0 && record.tick != last) return;
      out.rows.push_back(row);
      out.theta_rad.push_back(record.state[kneectl::state_index::theta]);
    });
    out.result = outcome.result;
    out.integrator_failure = outcome.integrator_failure;
    out.summary = metrics.summary();
  }
  py::dict d;
  // Every CSV column (csv_writer.hpp's list): float64, whole numbers int64.
#define KNEECTL_PY_COLUMN(name, type, value)                                                              \
  d[#name] = column<std::conditional_t<std::is_floating_point_v<type>, double, std::int64_t>>( \
      out.rows, [](const kneectl::CsvRow& r) { return r.name; });
  KNEECTL_CSV_COLUMNS(KNEECTL_PY_COLUMN)
#undef KNEECTL_PY_COLUMN
  py::array_t<double> theta(static_cast<py::ssize_t>(out.theta_rad.size()), out.theta_rad.data());
  d["theta_rad"] = theta;  // not a CSV column: the exact state, for feeding a Controller
  py::dict summary = summary_dict(out.summary);
  summary["status"] = kneectl::status_name(out.result.status);
  summary["failed_tick"] = out.result.failed_tick;
  if (!out.integrator_failure.empty()) summary["integrator_failure"] = out.integrator_failure;
  summary["warnings"] = out.warnings;
  d["summary"] = summary;
  return d;
}

// A controller from a config file (its controller.* and simulation.rate_hz),
// ticked from Python. The Scenario stays alive with it (a table reference's points).
class PyController {
 public:
  PyController(const std::string& config_path, const py::dict& overrides)
      : scenario_(std::make_unique<kneectl::Scenario>(kneectl::load_scenario(config_path, overrides_of(overrides)))),
        controller_(kneectl::controller_for(scenario_->loop.controller, scenario_->loop.fatigue_source)) {}

  py::dict tick(double theta_rad, std::optional<double> fatigue, std::optional<std::uint32_t> sequence,
                std::uint32_t missed_ticks, bool emergency_stop) {
    kneectl::SensorSample<double> s{};
    s.theta_rad = theta_rad;
    s.has_sequence = sequence.has_value();
    s.sequence = sequence.value_or(0);
    s.missed_ticks = missed_ticks;
    s.emergency_stop = emergency_stop;
    const kneectl::Command<double> c = fatigue ? controller_.tick(s, *fatigue) : controller_.tick(s);
    py::dict d;
    d["tick"] = c.tick;
    d["reference_rad"] = c.reference_rad;
    d["error_rad"] = c.error_rad;
    d["motor_torque_Nm"] = c.motor_torque_Nm;
    d["u_fes"] = c.u_fes;
    d["current_mA"] = c.current_mA;
    d["fatigue_estimate"] = c.fatigue_estimate;
    d["fatigue_std"] = c.fatigue_std;  // NaN with the observer
    d["disturbance_estimate_Nm"] = c.disturbance_estimate_Nm;  // NaN without the disturbance state
    d["mode"] = static_cast<int>(c.mode);
    d["stage"] = c.stage;
    d["status"] = c.status;
    d["fault"] = static_cast<int>(c.fault);
    return d;
  }
  void reset() { controller_.reset(); }  // keeps a latched fault
  void power_on_reset() { controller_.power_on_reset(); }
  int clear_fault(double theta_rad) {
    kneectl::SensorSample<double> s{};
    s.theta_rad = theta_rad;
    return static_cast<int>(controller_.clear_fault(s));
  }
  void emergency_stop() { controller_.emergency_stop(); }
  [[nodiscard]] double fatigue_estimate() const { return controller_.fatigue_estimate(); }
  [[nodiscard]] double rate_hz() const { return controller_.config().rate_hz; }
  [[nodiscard]] int fault() const { return static_cast<int>(controller_.fault()); }

 private:
  std::unique_ptr<kneectl::Scenario> scenario_;  // first: the controller's config points into it
  kneectl::HybridController<double> controller_;
};

// The sweep's CSV text (header and rows, as knee_sweep writes them) and the failed count.
py::tuple run_sweep(const std::string& config_path, const std::string& sweep_path, unsigned jobs,
                    std::uint64_t shard_index, std::uint64_t shard_count, const py::dict& overrides_dict,
                    const std::string& integrator, bool batched) {
  if (shard_count == 0 || shard_index >= shard_count)
    throw py::value_error("shard: expected (i, N) with 0 <= i < N");
  const std::vector<kneectl::Override> overrides = kneectl::with_sweep_integrator(integrator, overrides_of(overrides_dict));
  std::string text;
  std::uint64_t failed = 0;
  {
    py::gil_scoped_release release;
    const kneectl::SweepSpec spec = kneectl::load_sweep(sweep_path);
    const kneectl::SweepBase base = kneectl::load_sweep_base(config_path, overrides, spec);
    kneectl::SweepOptions options;
    options.jobs = jobs == 0 ? 1 : jobs;
    options.shard_index = shard_index;
    options.shard_count = shard_count;
    options.batched = batched;
    text = kneectl::sweep_csv_header(spec) + "\n";
    failed = kneectl::run_sweep(base, spec, options, [&text](const std::string& row) { text += row; });
  }
  return py::make_tuple(text, failed);
}

#if defined(KNEECTL_HAVE_FIT)
// knee_fit in process (issue 21): the report as knee_fit's --report-json text.
std::string run_fit(const std::string& config_path, const std::vector<std::string>& trials,
                    const std::vector<std::string>& keys, const std::vector<std::string>& validate,
                    int max_iterations) {
  kneectl::FitRequest request{config_path, trials, keys, validate, max_iterations};
  kneectl::FitReport report;
  {
    py::gil_scoped_release release;
    report = kneectl::fit(request);
  }
  return kneectl::report_json(report);
}
#endif

}  // namespace

PYBIND11_MODULE(_kneectl, m) {
  m.doc() = "kneectl: the knee hybrid neuroprosthesis controller (Ghajari et al. 2022); see docs/python.md";
  static py::exception<kneectl::ConfigError> config_error(m, "ConfigError", PyExc_ValueError);
  static py::exception<kneectl::SweepError> sweep_error(m, "SweepError", PyExc_ValueError);
#if defined(KNEECTL_HAVE_FIT)
  static py::exception<kneectl::FitInputError> fit_error(m, "FitError", PyExc_ValueError);
#endif
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const kneectl::ConfigError& e) {
      PyErr_SetString(config_error.ptr(), e.what());
    } catch (const kneectl::SweepError& e) {
      PyErr_SetString(sweep_error.ptr(), e.what());
#if defined(KNEECTL_HAVE_FIT)
    } catch (const kneectl::FitInputError& e) {
      PyErr_SetString(fit_error.ptr(), e.what());
#endif
    }
  });
  m.def("simulate", &simulate, py::arg("config_path"), py::arg("overrides") = py::dict(),
        py::arg("integrator") = "rk4", py::arg("decimate") = 1,
        "Run one scenario as knee_sim does: {column: numpy array} with the CSV's columns, theta_rad, and 'summary'.");
  py::class_<PyController>(m, "Controller", "HybridController<double> from a config file, ticked from Python")
      .def(py::init<const std::string&, const py::dict&>(), py::arg("config_path"), py::arg("overrides") = py::dict())
      .def("tick", &PyController::tick, py::arg("theta_rad"), py::arg("fatigue") = py::none(),
           py::arg("sequence") = py::none(), py::arg("missed_ticks") = 0, py::arg("emergency_stop") = false,
           "One control period on the measured angle (rad); returns the command as a dict")
      .def("reset", &PyController::reset, "Back to tick 0; a latched fault stays latched")
      .def("power_on_reset", &PyController::power_on_reset,
           "Back to tick 0 and forget a latched fault: power-on only, never to resume after a fault")
      .def("clear_fault", &PyController::clear_fault, py::arg("theta_rad"))
      .def("emergency_stop", &PyController::emergency_stop)
      .def_property_readonly("fatigue_estimate", &PyController::fatigue_estimate)
      .def_property_readonly("rate_hz", &PyController::rate_hz)
      .def_property_readonly("fault", &PyController::fault);
  m.def("run_sweep", &run_sweep, py::arg("config_path"), py::arg("sweep_path"), py::arg("jobs") = 1,
        py::arg("shard_index") = 0, py::arg("shard_count") = 1, py::arg("overrides") = py::dict(),
        py::arg("integrator") = kneectl::kSweepDefaultIntegrator, py::arg("batched") = true,
        "Run a sweep as knee_sweep does; returns (csv_text, failed_count)");
#if defined(KNEECTL_HAVE_FIT)
  m.def("run_fit", &run_fit, py::arg("config_path"), py::arg("trials"), py::arg("keys"),
        py::arg("validate") = std::vector<std::string>{}, py::arg("max_iterations") = 100,
        "Fit as knee_fit does; returns its --report-json text");
#endif
}
