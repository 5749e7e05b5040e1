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

# One knee_sweep scenario in process (needs src/'s kneectl_sweep): scenarios per core-second.
if(TARGET kneectl_sweep)
  add_executable(kneectl_bench_sweep bench_sweep.cpp)
  target_link_libraries(kneectl_bench_sweep PRIVATE kneectl_sweep kneectl_warnings benchmark::benchmark)
  target_compile_definitions(kneectl_bench_sweep PRIVATE KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# knee_fit's 11-key fit in process (needs apps/'s kneectl_fit, where Ceres built it).
if(TARGET kneectl_fit)
  add_executable(kneectl_bench_fit bench_fit.cpp)
  target_link_libraries(kneectl_bench_fit PRIVATE kneectl_fit kneectl_warnings benchmark::benchmark)
  target_compile_definitions(kneectl_bench_fit PRIVATE KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# A plain program, no benchmark library, for callgrind: runs a piece of work
# N times, so (count(2N) - count(N)) / N is the cost of one without start-up.
add_executable(kneectl_instr instr_count.cpp bench_support.hpp)
target_link_libraries(kneectl_instr PRIVATE kneectl::core kneectl_warnings)

# With tests on too: one smoke test that every benchmark program starts and
# runs each (non-scaling) benchmark once. It checks nothing about speed
# (performance is measured by scripts/bench.sh, never asserted in tests).
if(KNEECTL_BUILD_TESTS)
  foreach(_kneectl_bench IN ITEMS kneectl_bench_core kneectl_bench_cvode kneectl_bench_csv kneectl_bench_sweep)
    if(TARGET ${_kneectl_bench})
      add_test(NAME ${_kneectl_bench}_smoke
        COMMAND ${_kneectl_bench} --benchmark_min_time=0 --benchmark_filter=^BM_)
      set_tests_properties(${_kneectl_bench}_smoke PROPERTIES LABELS bench)
    endif()
  endforeach()
  # The fit's smoke runs the two-key fit only (the 11-key one takes seconds).
  if(TARGET kneectl_bench_fit)
    add_test(NAME kneectl_bench_fit_smoke
      COMMAND kneectl_bench_fit --benchmark_min_time=0 --benchmark_filter=^BM_FitTwoKeys)
    set_tests_properties(kneectl_bench_fit_smoke PROPERTIES LABELS bench)
  endif()
  add_test(NAME kneectl_instr_smoke COMMAND kneectl_instr tick 100)
  set_tests_properties(kneectl_instr_smoke PROPERTIES LABELS bench PASS_REGULAR_EXPRESSION "allocations 0 ")
endif()
