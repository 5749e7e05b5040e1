# Command-line programs.
find_package(CLI11 2.1 REQUIRED)

# One program from apps/NAME.cpp: CLI11, the project's warnings, its version.
function(kneectl_add_app name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} CLI11::CLI11 kneectl_warnings)
  target_compile_definitions(${name} PRIVATE KNEECTL_VERSION="${PROJECT_VERSION}")
endfunction()

kneectl_add_app(knee_sim kneectl::sim)
# The CVODE integrator (src/sim/cvode_stepper.*) is optional until its target exists.
if(TARGET kneectl_cvode)
  target_link_libraries(knee_sim PRIVATE kneectl_cvode)
  target_compile_definitions(knee_sim PRIVATE KNEECTL_HAVE_CVODE=1)
endif()

# knee_tune: one loop's gains by NLopt (docs/tuning.md). Built when NLopt is
# installed (Debian libnlopt-cxx-dev, scripts/install_deps.sh); the tuning
# library is src/sim/tuning.* and lives here because only knee_tune and its tests use it.
find_package(NLopt CONFIG QUIET)
if(NLopt_FOUND AND TARGET NLopt::nlopt)
  add_library(kneectl_tuning STATIC ${PROJECT_SOURCE_DIR}/src/sim/tuning.cpp ${PROJECT_SOURCE_DIR}/src/sim/tuning.hpp)
  target_link_libraries(kneectl_tuning PUBLIC kneectl::sim NLopt::nlopt PRIVATE kneectl_warnings)
  kneectl_add_app(knee_tune kneectl_tuning)
else()
  message(STATUS "knee_tune: NLopt not found (install libnlopt-cxx-dev); knee_tune is not built")
endif()

# knee_sweep: grids and seeded Monte Carlo over config keys, in process (docs/sweep.md).
kneectl_add_app(knee_sweep kneectl::sweep)

# knee_rt: knee_sim's loop paced at the controller's rate on CLOCK_MONOTONIC
# (issue 14, docs/firmware.md).
kneectl_add_app(knee_rt kneectl::sim kneectl::device)

# knee_fit: a patient's plant parameters from recorded trials by Ceres
# Solver (Debian libceres-dev, scripts/install_deps.sh; issue 21,
# docs/identification.md). The fitting library is src/sim/fit.* (also in the
# Python module as kneectl.fit).
find_package(Ceres CONFIG QUIET)
if(Ceres_FOUND)
  add_library(kneectl_fit STATIC ${PROJECT_SOURCE_DIR}/src/sim/fit.cpp ${PROJECT_SOURCE_DIR}/src/sim/fit_report.cpp
              ${PROJECT_SOURCE_DIR}/src/sim/fit.hpp)
  target_include_directories(kneectl_fit PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(kneectl_fit PUBLIC kneectl::sim PRIVATE Ceres::ceres kneectl_warnings)
  kneectl_add_app(knee_fit kneectl_fit)
else()
  message(STATUS "knee_fit: Ceres not found (install libceres-dev); knee_fit is not built")
endif()
