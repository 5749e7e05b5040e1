# Command-line programs.
find_package(CLI11 2.1 REQUIRED)

add_executable(knee_sim knee_sim.cpp)
target_link_libraries(knee_sim PRIVATE kneectl::sim CLI11::CLI11 kneectl_warnings)
target_compile_definitions(knee_sim PRIVATE KNEECTL_VERSION="${PROJECT_VERSION}")
# The CVODE integrator (src/cvode_stepper.*) is optional until its target exists.
if(TARGET kneectl_cvode)
  target_link_libraries(knee_sim PRIVATE kneectl_cvode)
  target_compile_definitions(knee_sim PRIVATE KNEECTL_HAVE_CVODE=1)
endif()
