// The CSV writer (src/csv_writer) on the paper scenario's 10,001 rows: to
// /dev/null (formatting and buffering only) and to a real temporary file
// (plus the kernel's write path). Items are rows; bytes are what was written.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <vector>

#include "bench_support.hpp"
#include "sim/csv_writer.hpp"

namespace {

const std::vector<kneectl::TickRecord<double>>& paper_records() {
  static const std::vector<kneectl::TickRecord<double>> records = [] {
    std::vector<kneectl::TickRecord<double>> r;
    r.reserve(kneectl::bench::kPaperRecords);
    kneectl::ClosedLoop<double> loop(kneectl::bench::paper_config<double>());
    loop.run([&r](const kneectl::TickRecord<double>& rec) { r.push_back(rec); });
    return r;
  }();
  return records;
}

void write_all(benchmark::State& state, std::FILE* out) {
  const auto& records = paper_records();
  for (auto _ : state) {
    std::rewind(out);
    kneectl::CsvWriter writer(out);
    writer.write_header();
    for (const auto& r : records) writer.write_row(r);
    if (!writer.flush()) state.SkipWithError("CSV write failed");
    benchmark::ClobberMemory();
  }
  const long bytes = std::ftell(out);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(records.size()));
  if (bytes > 0) {
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * bytes);
    state.counters["file_bytes"] = static_cast<double>(bytes);
  }
}

// The writer into an already open file (closed after); skipped if it is not.
void write_all_to(benchmark::State& state, std::FILE* out, const char* what) {
  if (out == nullptr) {
    state.SkipWithError(what);
    return;
  }
  write_all(state, out);
  std::fclose(out);
}

void BM_CsvWriterDevNull(benchmark::State& state) {
  write_all_to(state, std::fopen("/dev/null", "w"), "cannot open /dev/null");
}
BENCHMARK(BM_CsvWriterDevNull)->Unit(benchmark::kMillisecond);

void BM_CsvWriterTmpFile(benchmark::State& state) {
  write_all_to(state, std::tmpfile(), "cannot create a temporary file");
}
BENCHMARK(BM_CsvWriterTmpFile)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
