// Fuzz target: the sweep-file reader and the scenario draws (issue 20).
// kneectl::SweepError is the reader's one way to reject a file, and
// kneectl::ConfigError the base's (a drawn value the key does not take is a
// failed row, never an exception); anything else escaping, a crash, a
// sanitizer report or a hang is a finding. For a file the reader accepts:
// the error line names the file, draws are deterministic, every scenario
// outcome is one CSV row, and the first scenarios run (on a 1 s base, so an
// input stays fast).
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "fuzz_check.hpp"
#include "sim/sweep.hpp"

namespace {

bool one_line(const std::string& s) { return s.find('\n') == std::string::npos; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  kneectl::SweepSpec spec;
  try {
    spec = kneectl::load_sweep_text(text, "fuzz_sweep.yaml");
  } catch (const kneectl::SweepError& e) {
    const std::string what = e.what();
    KNEECTL_FUZZ_CHECK(what.rfind("fuzz_sweep.yaml", 0) == 0);
    KNEECTL_FUZZ_CHECK(one_line(what));
    return 0;
  }
  const kneectl::SweepLimits limits{};
  KNEECTL_FUZZ_CHECK(spec.parameters.size() <= limits.max_parameters);
  KNEECTL_FUZZ_CHECK(spec.scenario_count() >= 1 && spec.scenario_count() <= limits.max_scenarios);
  const std::string header = kneectl::sweep_csv_header(spec);
  KNEECTL_FUZZ_CHECK(one_line(header) && !header.empty());

  kneectl::SweepBase base;
  try {
    base = kneectl::load_sweep_base(std::string(KNEECTL_FUZZ_CONFIG_DIR) + "/paper.yaml",
                                    {{"simulation.duration_s", "1"}}, spec);
  } catch (const kneectl::SweepError& e) {
    KNEECTL_FUZZ_CHECK(one_line(e.what()));
    return 0;
  } catch (const kneectl::ConfigError& e) {
    KNEECTL_FUZZ_CHECK(one_line(e.what()));
    return 0;
  }
  const std::uint64_t n = spec.scenario_count() < 3 ? spec.scenario_count() : 3;
  for (std::uint64_t i = 0; i < n; ++i) {
    const kneectl::ScenarioDraw a = kneectl::draw_scenario(spec, i);
    const kneectl::ScenarioDraw b = kneectl::draw_scenario(spec, i);
    KNEECTL_FUZZ_CHECK(a.seed == b.seed && a.failure == b.failure && a.values.size() == b.values.size());
    for (std::size_t k = 0; k < a.values.size(); ++k)
      KNEECTL_FUZZ_CHECK(a.values[k].key_path == b.values[k].key_path && a.values[k].value == b.values[k].value);
    if (i > 0) continue;  // one run per input: a scenario is the slow part
    const kneectl::ScenarioOutcome out = kneectl::run_sweep_scenario(base, spec, i);
    KNEECTL_FUZZ_CHECK(!out.row.empty() && out.row.back() == '\n');
    KNEECTL_FUZZ_CHECK(one_line(out.row.substr(0, out.row.size() - 1)));
  }
  return 0;
}
