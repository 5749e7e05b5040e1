# Firmware (issue 6): cross-build firmware/ with arm-none-eabi for the
# Cortex-M4F, run it on QEMU mps2-an386, and compare with the host double run
# of the same scenario computed by fw_host_reference from the same headers.

# The host side of the comparison is always built.
add_executable(fw_host_reference fw_host_reference.cpp)
target_include_directories(fw_host_reference PRIVATE ${PROJECT_SOURCE_DIR}/firmware/include)
target_link_libraries(fw_host_reference PRIVATE kneectl::core kneectl::c kneectl_warnings)

# The patient parameter block (issue 14), host side: unit checks, and
# knee_sim --export-params of config/paper.yaml read back and re-written.
set(fw_blob_dir ${CMAKE_CURRENT_BINARY_DIR}/params_blobs)
if(TARGET knee_sim)
  add_executable(params_blob_test params_blob_test.cpp)
  target_link_libraries(params_blob_test PRIVATE kneectl::sim kneectl::c kneectl_warnings)
  target_include_directories(params_blob_test PRIVATE ${PROJECT_SOURCE_DIR}/firmware/include)  # bench_patient.hpp
  add_test(NAME params_blob_unit COMMAND params_blob_test)
  file(MAKE_DIRECTORY ${fw_blob_dir})
  add_test(NAME params_blob_export_paper
    COMMAND knee_sim --config ${PROJECT_SOURCE_DIR}/config/paper.yaml --export-params ${fw_blob_dir}/paper.bin)
  set_tests_properties(params_blob_export_paper PROPERTIES FIXTURES_SETUP fw_paper_blob)
  add_test(NAME params_blob_roundtrip_paper
    COMMAND params_blob_test --check-export ${fw_blob_dir}/paper.bin ${PROJECT_SOURCE_DIR}/config/paper.yaml)
  set_tests_properties(params_blob_roundtrip_paper PROPERTIES FIXTURES_REQUIRED fw_paper_blob)
  # Issue 24: the block carries everything kneectl_options does, so what C
  # API v3's block refused now exports and reads back, field for field.
  set(fw_blob_now_exported
    "pid_options|controller.motor_pid.anti_windup=back_calculation"
    "estimator|controller.fatigue_source=estimator|controller.estimator.angle_noise_deg=0.2|controller.estimator.disturbance_noise_Nm_per_sqrt_s=0.3"
    "hysteresis|controller.scheduler.type=hysteresis|controller.scheduler.recovery_threshold=0.97"
    "handover|controller.handover.type=blend|controller.feedforward=true")
  set(fw_blob_config_tests)
  foreach(entry IN LISTS fw_blob_now_exported)
    string(REPLACE "|" ";" parts "${entry}")
    list(POP_FRONT parts what)
    set(set_args)
    foreach(kv IN LISTS parts)
      list(APPEND set_args --set ${kv})
    endforeach()
    add_test(NAME params_blob_export_paper_${what}
      COMMAND knee_sim --config ${PROJECT_SOURCE_DIR}/config/paper.yaml ${set_args}
              --export-params ${fw_blob_dir}/paper_${what}.bin)
    add_test(NAME params_blob_roundtrip_paper_${what}
      COMMAND params_blob_test --check-export ${fw_blob_dir}/paper_${what}.bin ${PROJECT_SOURCE_DIR}/config/paper.yaml
              ${parts})
    set_tests_properties(params_blob_export_paper_${what} PROPERTIES FIXTURES_SETUP fw_blob_paper_${what})
    set_tests_properties(params_blob_roundtrip_paper_${what} PROPERTIES FIXTURES_REQUIRED fw_blob_paper_${what})
    list(APPEND fw_blob_config_tests params_blob_export_paper_${what} params_blob_roundtrip_paper_${what})
  endforeach()
  # Every shipped config exports and reads back, but those the C API cannot
  # express at all (simulation-only features), which are refused by key:
  # exit 3, one stderr line naming it, no file (export_refused.cmake).
  set(fw_simulation_only_configs "identification|controller.scheduler.type" "session_60min|controller.reference.type")
  file(GLOB fw_shipped_configs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/*.yaml)
  foreach(config IN LISTS fw_shipped_configs)
    get_filename_component(name ${config} NAME_WE)
    set(refused_key "")
    foreach(entry IN LISTS fw_simulation_only_configs)
      string(REPLACE "|" ";" parts "${entry}")
      list(GET parts 0 only)
      if(only STREQUAL name)
        list(GET parts 1 refused_key)
      endif()
    endforeach()
    if(refused_key)
      add_test(NAME params_blob_export_refuses_${name}
        COMMAND ${CMAKE_COMMAND} -DKNEE_SIM=$<TARGET_FILE:knee_sim> -DCONFIG=${config}
                -DOUT=${fw_blob_dir}/refused_${name}.bin -DKEY=${refused_key} -P ${CMAKE_CURRENT_SOURCE_DIR}/export_refused.cmake)
      list(APPEND fw_blob_config_tests params_blob_export_refuses_${name})
    elseif(NOT name STREQUAL "paper")
      add_test(NAME params_blob_export_${name} COMMAND knee_sim --config ${config} --export-params ${fw_blob_dir}/${name}.bin)
      add_test(NAME params_blob_roundtrip_${name} COMMAND params_blob_test --check-export ${fw_blob_dir}/${name}.bin ${config})
      set_tests_properties(params_blob_export_${name} PROPERTIES FIXTURES_SETUP fw_blob_${name})
      set_tests_properties(params_blob_roundtrip_${name} PROPERTIES FIXTURES_REQUIRED fw_blob_${name})
      list(APPEND fw_blob_config_tests params_blob_export_${name} params_blob_roundtrip_${name})
    endif()
  endforeach()
  # A config valid in double that the C API refuses in float: an angle noise
  # of 1e-44° is > 0 in double and 0 in float. One error line naming the C
  # field, from the float check itself.
  add_test(NAME params_blob_export_refuses_float_invalid
    COMMAND ${CMAKE_COMMAND} -DKNEE_SIM=$<TARGET_FILE:knee_sim> -DCONFIG=${PROJECT_SOURCE_DIR}/config/paper.yaml
            -DOUT=${fw_blob_dir}/refused_float.bin
            "-DSETS=controller.fatigue_source=estimator|controller.estimator.angle_noise_deg=1e-44"
            "-DKEY=in float, the C API refuses options.estimator.angle_noise_rad"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/export_refused.cmake)
  list(APPEND fw_blob_config_tests params_blob_export_refuses_float_invalid)
  # The firmware bench's tired patient (issue 24): its block (fixture
  # fw_tired_blob) and the record of its plant.
  add_test(NAME params_blob_export_tired_patient_fw
    COMMAND knee_sim --config ${PROJECT_SOURCE_DIR}/config/tired_patient.yaml --export-params ${fw_blob_dir}/tired_patient_fw.bin)
  add_test(NAME params_blob_bench_tired_patient
    COMMAND params_blob_test --write-bench ${PROJECT_SOURCE_DIR}/config/tired_patient.yaml ${fw_blob_dir}/tired_patient_bench.bin)
  add_test(NAME params_blob_export_tired_patient_observer
    COMMAND knee_sim --config ${PROJECT_SOURCE_DIR}/config/tired_patient.yaml --set controller.fatigue_source=observer
            --export-params ${fw_blob_dir}/tired_patient_observer.bin)
  set_tests_properties(params_blob_export_tired_patient_fw params_blob_bench_tired_patient
    params_blob_export_tired_patient_observer PROPERTIES FIXTURES_SETUP fw_tired_blob)
  list(APPEND fw_blob_config_tests params_blob_export_tired_patient_fw params_blob_bench_tired_patient
       params_blob_export_tired_patient_observer)
  set(fw_bad_blob_kinds payload_crc format_version format_v1 struct_size api_version)
  foreach(kind IN LISTS fw_bad_blob_kinds)
    add_test(NAME params_blob_make_${kind}
      COMMAND params_blob_test --make-bad ${kind} ${fw_blob_dir}/paper.bin ${fw_blob_dir}/bad_${kind}.bin)
    set_tests_properties(params_blob_make_${kind} PROPERTIES FIXTURES_REQUIRED fw_paper_blob
                         FIXTURES_SETUP fw_bad_blob_${kind} LABELS params_blob)
  endforeach()
  set_tests_properties(params_blob_unit params_blob_export_paper params_blob_roundtrip_paper ${fw_blob_config_tests}
    PROPERTIES LABELS params_blob)
endif()

find_program(KNEECTL_ARM_GXX arm-none-eabi-g++)
find_program(KNEECTL_ARM_NM arm-none-eabi-nm)
find_program(KNEECTL_ARM_SIZE arm-none-eabi-size)
find_program(KNEECTL_QEMU_ARM qemu-system-arm)
find_program(KNEECTL_ARM_OBJDUMP arm-none-eabi-objdump)
if(NOT KNEECTL_ARM_GXX OR NOT KNEECTL_ARM_NM OR NOT KNEECTL_ARM_SIZE OR NOT KNEECTL_ARM_OBJDUMP OR NOT KNEECTL_QEMU_ARM)
  message(STATUS "kneectl: firmware tests disabled: need arm-none-eabi-g++, -nm, -size, -objdump and qemu-system-arm "
                 "(scripts/install_deps.sh installs them)")
  return()
endif()

# The cross build is a separate CMake tree configured with the toolchain file
# only: no host CMAKE_*_FLAGS (the asan preset's sanitizers) and no
# CFLAGS/CXXFLAGS/LDFLAGS from the environment reach it. It is rebuilt on
# every build (its own ninja decides what is out of date).
include(ExternalProject)
get_target_property(kneectl_eigen_dirs Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
list(GET kneectl_eigen_dirs 0 kneectl_eigen_dir)
set(KNEECTL_FW_BINARY_DIR ${CMAKE_CURRENT_BINARY_DIR}/fw-build)
set(KNEECTL_FW_ELF ${KNEECTL_FW_BINARY_DIR}/fw.elf)
set(KNEECTL_FW_CTRL_ELF ${KNEECTL_FW_BINARY_DIR}/fw_ctrl_only.elf)
set(KNEECTL_FW_EXIT_ELF ${KNEECTL_FW_BINARY_DIR}/fw_exit_status.elf)
set(KNEECTL_FW_CAPI_LIB ${KNEECTL_FW_BINARY_DIR}/libfw_kneectl_c.a)
set(KNEECTL_FW_RT_ELFS)
foreach(rt IN ITEMS fw_rt fw_rt_bench fw_rt_default fw_rt_cost fw_rt_hang fw_rt_stall fw_rt_fault fw_rt_product fw_rt_product_hang)
  list(APPEND KNEECTL_FW_RT_ELFS ${KNEECTL_FW_BINARY_DIR}/${rt}.elf)
endforeach()
# Warnings are errors in the cross build exactly when they are in this one.
if(CMAKE_COMPILE_WARNING_AS_ERROR)
  set(kneectl_fw_warning_as_error ON)
else()
  set(kneectl_fw_warning_as_error OFF)
endif()
# The firmware's estimator (firmware/CMakeLists.txt's option of the same
# name), chosen here and passed down so the tests below know which firmware
# they test. Its default is the firmware's own default, read from that file,
# so a change of the firmware's default changes the tests with it (in a new
# build directory; an existing one keeps its cached value: -D it).
file(STRINGS ${PROJECT_SOURCE_DIR}/firmware/CMakeLists.txt fw_estimator_option REGEX "^option\\(KNEECTL_FW_ESTIMATOR ")
set(fw_estimator_default OFF)
if(fw_estimator_option MATCHES "[ \t]ON\\)")
  set(fw_estimator_default ON)
endif()
option(KNEECTL_FW_ESTIMATOR "firmware tests: build the fatigue estimator into the firmware" ${fw_estimator_default})
message(STATUS "kneectl: firmware tests with the estimator built in: ${KNEECTL_FW_ESTIMATOR}")
ExternalProject_Add(kneectl_firmware
  SOURCE_DIR ${PROJECT_SOURCE_DIR}/firmware
  BINARY_DIR ${KNEECTL_FW_BINARY_DIR}
  CONFIGURE_COMMAND ${CMAKE_COMMAND} -E env --unset=CFLAGS --unset=CXXFLAGS --unset=CPPFLAGS --unset=LDFLAGS
    ${CMAKE_COMMAND} -S <SOURCE_DIR> -B <BINARY_DIR> -G ${CMAKE_GENERATOR}
    --toolchain ${PROJECT_SOURCE_DIR}/firmware/arm-none-eabi.cmake
    -DCMAKE_BUILD_TYPE=Release
    -DKNEECTL_ROOT=${PROJECT_SOURCE_DIR}
    -DKNEECTL_EIGEN_INCLUDE_DIR=${kneectl_eigen_dir}
    -DCMAKE_COMPILE_WARNING_AS_ERROR=${kneectl_fw_warning_as_error}
    -DKNEECTL_FW_ESTIMATOR=${KNEECTL_FW_ESTIMATOR}
  BUILD_COMMAND ${CMAKE_COMMAND} --build <BINARY_DIR>
  INSTALL_COMMAND ""
  BUILD_ALWAYS ON
  BUILD_BYPRODUCTS ${KNEECTL_FW_CAPI_LIB} ${KNEECTL_FW_ELF} ${KNEECTL_FW_CTRL_ELF} ${KNEECTL_FW_EXIT_ELF}
                   ${KNEECTL_FW_RT_ELFS}
  USES_TERMINAL_BUILD ON)

set(fw_dir ${CMAKE_CURRENT_SOURCE_DIR})
# Every fw_rt* run is under -icount shift=7: 128 ns of virtual time per
# instruction (a 10 ms tick has room for 78,125), idle time skipped.
set(fw_icount_shift 7)

# fw_qemu_test(NAME ELF elf OUTPUT file STATUS n [TEXTS "a|b"] [BLOB file] [BENCH file] [ICOUNT])
# One firmware image run on QEMU by run_qemu.cmake: its exit status must be n
# and every text of TEXTS must appear in what it printed (kept in OUTPUT).
# ICOUNT runs it under -icount; BLOB loads a parameter block into its sector,
# BENCH a bench patient record after it (kneectl_fw/bench_patient.hpp).
function(fw_qemu_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "ICOUNT" "ELF;OUTPUT;STATUS;TEXTS;BLOB;BENCH" "")
  set(args -DQEMU=${KNEECTL_QEMU_ARM} -DELF=${arg_ELF} -DOUTPUT=${arg_OUTPUT} -DEXPECT_STATUS=${arg_STATUS})
  if(arg_ICOUNT)
    list(APPEND args -DICOUNT_SHIFT=${fw_icount_shift})
  endif()
  if(arg_BLOB)
    list(APPEND args -DPARAMS_BLOB=${arg_BLOB})
  endif()
  if(arg_BENCH)
    list(APPEND args -DBENCH_BLOB=${arg_BENCH})
  endif()
  if(arg_TEXTS)
    list(APPEND args "-DEXPECT_TEXTS=${arg_TEXTS}")
  endif()
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} ${args} -P ${fw_dir}/run_qemu.cmake)
endfunction()

# fw_matches_paper(FIGURES_TEST TRACE_TEST OUTPUT FIXTURE): a paper run's
# output has the host double run's figures (the tolerances of issue 6) and the
# same bits at every tick as the loop in main (fw.elf).
function(fw_matches_paper figures_test trace_test output fixture)
  add_test(NAME ${figures_test} COMMAND fw_host_reference --compare ${output})
  add_test(NAME ${trace_test}
    COMMAND fw_host_reference --same-trace ${CMAKE_CURRENT_BINARY_DIR}/fw_paper_output.txt ${output})
  set_tests_properties(${figures_test} PROPERTIES FIXTURES_REQUIRED ${fixture})
  set_tests_properties(${trace_test} PROPERTIES FIXTURES_REQUIRED "${fixture};firmware_paper_output")
endfunction()

# fw_bench_matches_host(NAME CONFIG config BLOB blob BENCH record FIXTURE f [SETS k=v ...]):
# fw_rt_bench with a parameter block and a bench patient record on QEMU
# (NAME_qemu), and its samples against the host float run of CONFIG with the
# SETS overrides (NAME_matches_host_float: params_blob_test --compare-run).
# Appends both to fw_rt_blob_tests.
function(fw_bench_matches_host name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "CONFIG;BLOB;BENCH;FIXTURE" "SETS")
  set(output ${CMAKE_CURRENT_BINARY_DIR}/${name}_output.txt)
  fw_qemu_test(${name}_qemu
    ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt_bench.elf OUTPUT ${output} STATUS 0 ICOUNT BLOB ${arg_BLOB} BENCH ${arg_BENCH}
    TEXTS "bench patient: the record's|rt run ok|rt_overruns 0")
  set_tests_properties(${name}_qemu PROPERTIES FIXTURES_REQUIRED ${arg_FIXTURE} FIXTURES_SETUP ${name}_output
                       TIMEOUT 300)
  add_test(NAME ${name}_matches_host_float COMMAND params_blob_test --compare-run ${arg_CONFIG} ${output} ${arg_SETS})
  set_tests_properties(${name}_matches_host_float PROPERTIES FIXTURES_REQUIRED ${name}_output)
  set(fw_rt_blob_tests ${fw_rt_blob_tests} ${name}_qemu ${name}_matches_host_float PARENT_SCOPE)
endfunction()

fw_qemu_test(firmware_paper_qemu
  ELF ${KNEECTL_FW_ELF} OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fw_paper_output.txt STATUS 0
  TEXTS "kneectl-figures-end")
set_tests_properties(firmware_paper_qemu PROPERTIES FIXTURES_SETUP firmware_paper_output TIMEOUT 300)

add_test(NAME firmware_matches_host
  COMMAND fw_host_reference --compare ${CMAKE_CURRENT_BINARY_DIR}/fw_paper_output.txt)
set_tests_properties(firmware_matches_host PROPERTIES FIXTURES_REQUIRED firmware_paper_output)

fw_qemu_test(firmware_ctrl_only_qemu
  ELF ${KNEECTL_FW_CTRL_ELF} OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fw_ctrl_only_output.txt STATUS 0
  TEXTS "ctrl_only ok")

# A failing firmware must fail its test: the exit status reaches ctest.
fw_qemu_test(firmware_exit_status_propagates
  ELF ${KNEECTL_FW_EXIT_ELF} OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fw_exit_status_output.txt STATUS 7)

add_test(NAME firmware_no_heap_no_double
  COMMAND ${CMAKE_COMMAND} -DNM=${KNEECTL_ARM_NM} "-DELFS=${KNEECTL_FW_ELF}$<SEMICOLON>${KNEECTL_FW_CTRL_ELF}"
          -P ${fw_dir}/check_elf.cmake)

# Issue 20's safety pass (sample consistency, the latch across re-init, safe
# commands on error returns, plausibility bounds) took the controller-only
# image from 25,832 B to 28,112 B, and with issue 22's stimulator take-over
# merged to 28,992 B: the budget moves from 26 KiB to 29 KiB.
# Issue 19 deleted the C API's field-path tables and sized the controller
# storage to the firmware's configuration (768 B): 27,952 B of flash and 776 B
# of static RAM, so the ratchet comes down to 28 KiB and 1 KiB.
# Issue 24 (the firmware starts through kneectl_init_with_options(), block
# v2) left the options' C paths out of the firmware (KNEECTL_C_OPTION_PATHS=0):
# 26,872 B / 776 B; the product image 33,776 B -> 34,264 B. Budgets unchanged.
# Issue 24 built the fatigue estimator in (its firmware-grade form, the
# firmware at -Os): 27,432 B / 1,032 B. The budgets become the issue's, 28 KiB
# of flash and 2 KiB of static RAM. Without the estimator
# (-DKNEECTL_FW_ESTIMATOR=OFF) it is 22,192 B / 776 B, held to issue 19's
# aim of 22 KiB and the RAM it had before the estimator.
if(KNEECTL_FW_ESTIMATOR)
  set(fw_ctrl_flash_budget 28672)
  set(fw_ctrl_ram_budget 2048)
else()
  set(fw_ctrl_flash_budget 22528)
  set(fw_ctrl_ram_budget 1024)
endif()
add_test(NAME firmware_controller_size
  COMMAND ${CMAKE_COMMAND} -DSIZE=${KNEECTL_ARM_SIZE} -DELF=${KNEECTL_FW_CTRL_ELF} -DOBJECT=${KNEECTL_FW_CAPI_LIB}
          -DFLASH_BUDGET=${fw_ctrl_flash_budget} -DRAM_BUDGET=${fw_ctrl_ram_budget} -P ${fw_dir}/size_report.cmake)

set_tests_properties(firmware_paper_qemu firmware_matches_host firmware_ctrl_only_qemu
  firmware_exit_status_propagates firmware_no_heap_no_double firmware_controller_size
  PROPERTIES LABELS firmware)

# ---- issue 14: the firmware as firmware (docs/firmware.md) --------------------
set(fw_rt_out ${CMAKE_CURRENT_BINARY_DIR})
# The paper scenario through the SysTick interrupt path, default parameters.
fw_qemu_test(firmware_rt_paper_qemu
  ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt_default.elf OUTPUT ${fw_rt_out}/fw_rt_default_output.txt STATUS 0 ICOUNT
  TEXTS "rt run ok|rt_overruns 0|rt_missed_ticks 0|kneectl-figures-end")
set_tests_properties(firmware_rt_paper_qemu PROPERTIES FIXTURES_SETUP firmware_rt_output TIMEOUT 300)
fw_matches_paper(firmware_rt_matches_host firmware_rt_same_bits_as_main_loop
  ${fw_rt_out}/fw_rt_default_output.txt firmware_rt_output)

# A tick that hangs on purpose at tick 500: the watchdog (NMI) takes the
# outputs to 0 N·m / 0 mA (they were live: 20 mA of stimulation before).
fw_qemu_test(firmware_rt_watchdog_safe_state
  ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt_hang.elf OUTPUT ${fw_rt_out}/fw_rt_hang_output.txt STATUS 66 ICOUNT
  TEXTS "hal_fault source 2 code 0 sample 500|hal_actuators enabled 0 torque_Nm 0.000000|hal_actuators current_mA 0.000000|hal_actuators level 0.000000|FAULT watchdog")
# The product image with a hung tick: watchdog NMI, reset on the second
# expiry, then no tick runs again (fault latch).
add_test(NAME firmware_rt_product_watchdog_reset_stays_safe
  COMMAND ${CMAKE_COMMAND} -DQEMU=${KNEECTL_QEMU_ARM} -DELF=${KNEECTL_FW_BINARY_DIR}/fw_rt_product_hang.elf
          -DLOG=${fw_rt_out}/fw_rt_product_hang_qemu.log -DICOUNT_SHIFT=${fw_icount_shift} -DSECONDS=4
          -P ${fw_dir}/watchdog_reset.cmake)
# A tick that runs 1.5 periods at tick 500: counted as an overrun; the next
# tick runs late but runs (no release lost, no fault), within the watchdog.
fw_qemu_test(firmware_rt_overrun_counted
  ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt_stall.elf OUTPUT ${fw_rt_out}/fw_rt_stall_output.txt STATUS 0 ICOUNT
  TEXTS "rt run ok|rt_overruns 1|rt_missed_ticks 0|rt_isr_max_tick 500|rt_faults_reported 0")
# A tick that executes an undefined instruction at tick 500: HardFault, safe first.
fw_qemu_test(firmware_rt_hardfault_safe_state
  ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt_fault.elf OUTPUT ${fw_rt_out}/fw_rt_fault_output.txt STATUS 67 ICOUNT
  TEXTS "hal_fault source 3|hal_actuators enabled 0 torque_Nm 0.000000|hal_actuators current_mA 0.000000|FAULT HardFault")

# Instructions per tick (icount_report.cmake). Bounds from the measurement at
# issue 14 (see docs/firmware.md): controller + supervisor worst tick 961
# instructions, bound 1,200 (+25 %); supervisor alone 153, bound 200 (+30 %);
# whole SysTick handler of fw_rt_default 1,082, bound 1,500 (+39 %, room for
# a HAL that does more than this one). The issue's target, 5,000, is checked
# as well. Issue 24's -Os (for the flash budget with the estimator built in)
# took the observer's tick to 1,456 and the handler to 1,583: bounds 1,800
# and 2,000 (+24 %, +26 %); the supervisor, 182, keeps 200.
fw_qemu_test(firmware_rt_cost_qemu
  ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt_cost.elf OUTPUT ${fw_rt_out}/fw_rt_cost_output.txt STATUS 0 ICOUNT
  TEXTS "rt run ok|rt_sup_max_counts")
set_tests_properties(firmware_rt_cost_qemu PROPERTIES FIXTURES_SETUP firmware_rt_cost_output TIMEOUT 300)
add_test(NAME firmware_rt_instructions_per_tick
  COMMAND ${CMAKE_COMMAND} "-DOUTPUTS=${fw_rt_out}/fw_rt_default_output.txt$<SEMICOLON>${fw_rt_out}/fw_rt_cost_output.txt"
          -DICOUNT_SHIFT=${fw_icount_shift} "-DBOUNDS=ctrl=1800$<SEMICOLON>sup=200$<SEMICOLON>isr=2000" -DTARGET=5000
          -P ${fw_dir}/icount_report.cmake)
set_tests_properties(firmware_rt_instructions_per_tick PROPERTIES
  FIXTURES_REQUIRED "firmware_rt_output;firmware_rt_cost_output")
# Issue 24: the supervised tick with μ̂ from the fatigue estimator (its
# firmware-grade form): worst 4,371 instructions, mean 4,357; the whole
# handler 4,702. The bound is the issue's budget, 5,000 (its stretch is
# 3,000), on the supervised tick and on the handler.
set(fw_rt_estimator_tests)
if(KNEECTL_FW_ESTIMATOR)
  fw_qemu_test(firmware_rt_cost_estimator_qemu
    ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt_cost_estimator.elf OUTPUT ${fw_rt_out}/fw_rt_cost_estimator_output.txt STATUS 0
    ICOUNT TEXTS "rt run ok|rt_overruns 0|rt_ctrl_max_counts")
  set_tests_properties(firmware_rt_cost_estimator_qemu PROPERTIES FIXTURES_SETUP firmware_rt_cost_estimator_output
                       TIMEOUT 300)
  add_test(NAME firmware_rt_estimator_instructions_per_tick
    COMMAND ${CMAKE_COMMAND} -DOUTPUTS=${fw_rt_out}/fw_rt_cost_estimator_output.txt -DICOUNT_SHIFT=${fw_icount_shift}
            "-DBOUNDS=ctrl=5000$<SEMICOLON>isr=5000" -DTARGET=5000 -P ${fw_dir}/icount_report.cmake)
  set_tests_properties(firmware_rt_estimator_instructions_per_tick PROPERTIES
    FIXTURES_REQUIRED firmware_rt_cost_estimator_output)
  # The estimator's parts timed one by one (docs/firmware.md section 11): it runs.
  fw_qemu_test(firmware_estimator_parts_qemu
    ELF ${KNEECTL_FW_BINARY_DIR}/fw_estimator_parts.elf OUTPUT ${fw_rt_out}/fw_estimator_parts_output.txt STATUS 0
    ICOUNT TEXTS "estimator_part correct counts|estimator_part predict_2_ticks_with_d counts|estimator parts ok")
  set(fw_rt_estimator_tests firmware_rt_cost_estimator_qemu firmware_rt_estimator_instructions_per_tick
      firmware_estimator_parts_qemu)
endif()

# The product image: no semihosting instruction, its flash and RAM. Budgets
# from the measurement at issue 14 (flash 28,344 B, static RAM 2,892 B),
# about +12 % and +24 %: a ratchet against unnoticed growth. Issue 20's
# safety pass took the flash to 33,504 B: 31 KiB became 34 KiB.
add_test(NAME firmware_rt_product_no_semihosting
  COMMAND ${CMAKE_COMMAND} -DOBJDUMP=${KNEECTL_ARM_OBJDUMP} -DELF=${KNEECTL_FW_BINARY_DIR}/fw_rt_product.elf
          -P ${fw_dir}/check_no_semihosting.cmake)
add_test(NAME firmware_rt_product_size
  COMMAND ${CMAKE_COMMAND} -DSIZE=${KNEECTL_ARM_SIZE} -DELF=${KNEECTL_FW_BINARY_DIR}/fw_rt_product.elf
          -DOBJECT=${KNEECTL_FW_CAPI_LIB} -DFLASH_BUDGET=34816 -DRAM_BUDGET=3584
          "-DLABEL=product image (tick, HAL with the simulated knee, controller, parameter block)"
          -P ${fw_dir}/size_report.cmake)
add_test(NAME firmware_rt_no_heap_no_double
  COMMAND ${CMAKE_COMMAND} -DNM=${KNEECTL_ARM_NM}
          "-DELFS=${KNEECTL_FW_BINARY_DIR}/fw_rt_default.elf$<SEMICOLON>${KNEECTL_FW_BINARY_DIR}/fw_rt_product.elf"
          -P ${fw_dir}/check_elf.cmake)

# The firmware with config/paper.yaml's parameter block in its flash sector:
# the paper run again, the same bits; every refused block leaves the outputs
# off and no tick runs (exit status 5).
set(fw_rt_blob_tests)
if(TARGET knee_sim)
  fw_qemu_test(firmware_rt_paper_blob_qemu
    ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt.elf OUTPUT ${fw_rt_out}/fw_rt_blob_output.txt STATUS 0 BLOB ${fw_blob_dir}/paper.bin ICOUNT
    TEXTS "rt run ok|kneectl-figures-end")
  set_tests_properties(firmware_rt_paper_blob_qemu PROPERTIES FIXTURES_REQUIRED fw_paper_blob
                       FIXTURES_SETUP firmware_rt_blob_output TIMEOUT 300)
  fw_matches_paper(firmware_rt_paper_blob_matches_host firmware_rt_paper_blob_same_bits
    ${fw_rt_out}/fw_rt_blob_output.txt firmware_rt_blob_output)
  list(APPEND fw_rt_blob_tests firmware_rt_paper_blob_qemu firmware_rt_paper_blob_matches_host
       firmware_rt_paper_blob_same_bits)
  foreach(kind IN LISTS fw_bad_blob_kinds)
    fw_qemu_test(firmware_rt_refuses_${kind}
      ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt.elf OUTPUT ${fw_rt_out}/fw_rt_bad_${kind}_output.txt STATUS 5 BLOB ${fw_blob_dir}/bad_${kind}.bin ICOUNT
      TEXTS "params refused: ${kind}|hal_fault source 9|hal_actuators enabled 0 torque_Nm 0.000000|hal_actuators current_mA 0.000000|rt_ticks 0")
    set_tests_properties(firmware_rt_refuses_${kind} PROPERTIES FIXTURES_REQUIRED fw_bad_blob_${kind})
    list(APPEND fw_rt_blob_tests firmware_rt_refuses_${kind})
  endforeach()
  # Issue 24: config/tired_patient.yaml's v2 block (fatigue_source: estimator)
  # on the bench's tired patient, against the host float run of the same
  # block (params_blob_test --compare-run). Without the estimator in the
  # firmware the block is refused by its own code, outputs off, no tick.
  if(KNEECTL_FW_ESTIMATOR)
    fw_bench_matches_host(firmware_rt_tired_patient CONFIG ${PROJECT_SOURCE_DIR}/config/tired_patient.yaml
      BLOB ${fw_blob_dir}/tired_patient_fw.bin BENCH ${fw_blob_dir}/tired_patient_bench.bin FIXTURE fw_tired_blob)
    # The paper run with μ̂ from the estimator (the firmware's fast form)
    # against the host float run (the reference form): μ̂ within 1e-5.
    add_test(NAME params_blob_export_paper_estimator_fw
      COMMAND knee_sim --config ${PROJECT_SOURCE_DIR}/config/paper.yaml --set controller.fatigue_source=estimator
              --export-params ${fw_blob_dir}/paper_estimator_fw.bin)
    add_test(NAME params_blob_bench_paper
      COMMAND params_blob_test --write-bench ${PROJECT_SOURCE_DIR}/config/paper.yaml ${fw_blob_dir}/paper_bench.bin)
    set_tests_properties(params_blob_export_paper_estimator_fw params_blob_bench_paper PROPERTIES
                         FIXTURES_SETUP fw_paper_estimator_blob)
    fw_bench_matches_host(firmware_rt_paper_estimator CONFIG ${PROJECT_SOURCE_DIR}/config/paper.yaml
      BLOB ${fw_blob_dir}/paper_estimator_fw.bin BENCH ${fw_blob_dir}/paper_bench.bin FIXTURE fw_paper_estimator_blob
      SETS controller.fatigue_source=estimator)
    list(APPEND fw_rt_blob_tests params_blob_export_paper_estimator_fw params_blob_bench_paper)
  else()
    fw_qemu_test(firmware_rt_refuses_no_estimator
      ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt.elf OUTPUT ${fw_rt_out}/fw_rt_no_estimator_output.txt STATUS 5 ICOUNT
      BLOB ${fw_blob_dir}/tired_patient_fw.bin
      TEXTS "params refused: no_estimator|hal_fault source 9 code 112|hal_actuators enabled 0 torque_Nm 0.000000|hal_actuators current_mA 0.000000|rt_ticks 0")
    set_tests_properties(firmware_rt_refuses_no_estimator PROPERTIES FIXTURES_REQUIRED fw_tired_blob)
    list(APPEND fw_rt_blob_tests firmware_rt_refuses_no_estimator)
  endif()
  # A bench record is used only whole (magic, CRC-32, substeps and length in
  # range; bench_patient.hpp): one flipped byte and the bench runs the
  # paper's patient instead, and says so.
  add_test(NAME params_blob_bench_corrupted
    COMMAND params_blob_test --corrupt-bench ${fw_blob_dir}/tired_patient_bench.bin ${fw_blob_dir}/tired_patient_bench_bad.bin)
  set_tests_properties(params_blob_bench_corrupted PROPERTIES FIXTURES_REQUIRED fw_tired_blob FIXTURES_SETUP fw_bad_bench)
  fw_qemu_test(firmware_rt_bench_refuses_corrupted_record
    ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt_bench.elf OUTPUT ${fw_rt_out}/fw_rt_bad_bench_output.txt STATUS 0 ICOUNT
    BLOB ${fw_blob_dir}/tired_patient_observer.bin BENCH ${fw_blob_dir}/tired_patient_bench_bad.bin
    TEXTS "bench patient: the paper's|rt run ok")
  set_tests_properties(firmware_rt_bench_refuses_corrupted_record PROPERTIES FIXTURES_REQUIRED "fw_tired_blob;fw_bad_bench")
  list(APPEND fw_rt_blob_tests params_blob_bench_corrupted firmware_rt_bench_refuses_corrupted_record)
  # The same bench with the observer (no estimator needed): the block's v2
  # path and the bench's tired patient reproduce the host float run in any
  # firmware.
  fw_bench_matches_host(firmware_rt_tired_patient_observer CONFIG ${PROJECT_SOURCE_DIR}/config/tired_patient.yaml
    BLOB ${fw_blob_dir}/tired_patient_observer.bin BENCH ${fw_blob_dir}/tired_patient_bench.bin FIXTURE fw_tired_blob
    SETS controller.fatigue_source=observer)
endif()
# No block at all (an empty sector): refused as "magic".
fw_qemu_test(firmware_rt_refuses_missing_blob
  ELF ${KNEECTL_FW_BINARY_DIR}/fw_rt.elf OUTPUT ${fw_rt_out}/fw_rt_no_blob_output.txt STATUS 5 ICOUNT
  TEXTS "params refused: magic|hal_actuators enabled 0 torque_Nm 0.000000|rt_ticks 0")
list(APPEND fw_rt_blob_tests firmware_rt_refuses_missing_blob)

set_tests_properties(${fw_rt_blob_tests} ${fw_rt_estimator_tests} firmware_rt_paper_qemu firmware_rt_matches_host firmware_rt_same_bits_as_main_loop
  firmware_rt_watchdog_safe_state firmware_rt_product_watchdog_reset_stays_safe firmware_rt_overrun_counted firmware_rt_hardfault_safe_state firmware_rt_cost_qemu
  firmware_rt_instructions_per_tick firmware_rt_product_no_semihosting firmware_rt_product_size
  firmware_rt_no_heap_no_double PROPERTIES LABELS firmware)
