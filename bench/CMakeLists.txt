# Google Benchmark programs and the callgrind counting driver (issue 7).
# Off by default (KNEECTL_BUILD_BENCH); scripts/bench.sh configures a Release
# build with it on in build/bench and runs everything.
find_package(benchmark REQUIRED)

# The core: controller tick, plant right-hand side, one RK4 tick, the paper
# scenario with RK4, and how the scenario scales with duration and substeps.
add_executable(kneectl_bench_core bench_core.cpp bench_support.hpp)
target_link_libraries(kneectl_bench_core PRIVATE kneectl::core kneectl_warnings benchmark::benchmark)

# The paper scenario with CVODE (needs src/'s kneectl_cvode).
if(TARGET kneectl_cvode)
  add_executable(kneectl_bench_cvode bench_cvode.cpp bench_support.hpp)
  target_link_libraries(kneectl_bench_cvode PRIVATE kneectl_cvode kneectl_warnings benchmark::benchmark)
endif()

# The CSV writer on the paper scenario's 10,001 rows (needs src/'s kneectl_sim).
if(TARGET kneectl_sim)
  add_executable(kneectl_bench_csv bench_csv.cpp bench_support.hpp)
  target_link_libraries(kneectl_bench_csv PRIVATE kneectl_sim kneectl_warnings benchmark::benchmark)
endif()

# A plain program, no benchmark library, for callgrind: runs a piece of work
# N times, so (count(2N) - count(N)) / N is the cost of one without start-up.
add_executable(kneectl_instr instr_count.cpp bench_support.hpp)
target_link_libraries(kneectl_instr PRIVATE kneectl::core kneectl_warnings)
