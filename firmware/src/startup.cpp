// Minimal Cortex-M4F start-up for QEMU mps2-an386: vector table, FPU enable
// before any floating-point instruction, .data copy, .bss zero, C++ static
// constructors, kneectl_fw_main().
//
// Faults (HardFault, MemManage, BusFault, UsageFault, NMI, an unexpected
// interrupt) first put the outputs in the safe state through the HAL
// (kneectl_hal_disable_outputs(), hal.h), then report the fault to the HAL.
// An NMI whose source is the watchdog is reported as the watchdog. The fault
// is also latched in RAM that a reset does not clear (.noinit), so that after
// the watchdog's reset the firmware stays in the safe state (rt_main.cpp)
// until the board loses power.
// Test builds (KNEECTL_FW_SEMIHOSTING) then print the fault's name and end
// the emulation with status 64 + source (KNEECTL_FW_FAULT_*), and main's
// return value is the exit status. Product builds have no semihosting call
// at all (a bkpt halts a board without a debugger): they wait, outputs off,
// for the watchdog's reset.
#include <cstddef>
#include <cstdint>

#include "kneectl_fw/hal.h"
#include "mps2_an386.hpp"
#if defined(KNEECTL_FW_SEMIHOSTING)
#include "semihosting.hpp"
#endif

inline constexpr std::uint32_t kneectl_fw_fault_latch_magic = 0x544C5546u;  // "FULT"

extern "C" {
// Linker script symbols (mps2_an386.ld).
extern std::uint32_t __stack_top;
extern std::uint32_t __data_start;
extern std::uint32_t __data_end;
extern const std::uint32_t __data_load;
extern std::uint32_t __bss_start;
extern std::uint32_t __bss_end;
using InitFunction = void (*)();
extern const InitFunction __preinit_array_start[];
extern const InitFunction __preinit_array_end[];
extern const InitFunction __init_array_start[];
extern const InitFunction __init_array_end[];

// The application entry point (C++ forbids calling ::main).
int kneectl_fw_main();
[[noreturn]] void Reset_Handler();
[[noreturn]] void kneectl_fw_start();
[[noreturn]] void Default_Handler();
// {magic, source} once a fault handler ran; in .noinit, so a reset keeps it.
[[gnu::section(".noinit")]] volatile std::uint32_t kneectl_fw_fault_latch[2];
// The tick (rt_tick.cpp) and the simulated plant's step (hal_mps2_sim.cpp);
// an image without them gets Default_Handler, i.e. the fault path.
void SysTick_Handler();
void PendSV_Handler();
}
extern "C" [[gnu::weak]] void SysTick_Handler() { Default_Handler(); }
extern "C" [[gnu::weak]] void PendSV_Handler() { Default_Handler(); }

namespace {

[[noreturn]] void fault(std::uint32_t source, std::uint32_t code, const char* name) noexcept {
  kneectl_hal_disable_outputs();  // first: nothing below may run before the outputs are off
  // Latched across the watchdog's reset: the firmware then stays safe (rt_main.cpp).
  kneectl_fw_fault_latch[0] = kneectl_fw_fault_latch_magic;
  kneectl_fw_fault_latch[1] = source;
  kneectl_hal_report_fault(source, code);
#if defined(KNEECTL_FW_SEMIHOSTING)
  kneectl_fw::semihosting::write("FAULT ");
  kneectl_fw::semihosting::write(name);
  kneectl_fw::semihosting::write("\n");
  kneectl_fw::semihosting::exit(64 + static_cast<int>(source));
#else
  static_cast<void>(name);
  for (;;) asm volatile("wfi");  // outputs off; the unkicked watchdog resets the board
#endif
}

namespace hw = kneectl_fw::mps2;

extern "C" [[noreturn]] void NMI_Handler() {
  if (kneectl_hal_watchdog_fired() != 0) fault(KNEECTL_FW_FAULT_WATCHDOG, 0, "watchdog");
  fault(KNEECTL_FW_FAULT_NMI, 0, "NMI");
}
extern "C" [[noreturn]] void HardFault_Handler() { fault(KNEECTL_FW_FAULT_HARDFAULT, hw::reg(hw::scb_hfsr), "HardFault"); }
extern "C" [[noreturn]] void MemManage_Handler() { fault(KNEECTL_FW_FAULT_MEMMANAGE, hw::reg(hw::scb_cfsr), "MemManage"); }
extern "C" [[noreturn]] void BusFault_Handler() { fault(KNEECTL_FW_FAULT_BUSFAULT, hw::reg(hw::scb_cfsr), "BusFault"); }
extern "C" [[noreturn]] void UsageFault_Handler() { fault(KNEECTL_FW_FAULT_USAGEFAULT, hw::reg(hw::scb_cfsr), "UsageFault"); }
extern "C" [[noreturn]] void Default_Handler() {
  std::uint32_t ipsr = 0;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  fault(KNEECTL_FW_FAULT_UNEXPECTED_IRQ, ipsr & 0x1FFu, "unexpected interrupt");
}

using Handler = void (*)();

// Armv7-M vector table: initial SP, then the 15 system exceptions. No
// peripheral interrupt is enabled, so none needs an entry.
struct VectorTable {
  const void* initial_sp;
  Handler handlers[15];
};

[[gnu::section(".isr_vector"), gnu::used]] constexpr VectorTable vector_table{
    &__stack_top,
    {
        Reset_Handler,
        NMI_Handler,
        HardFault_Handler,
        MemManage_Handler,
        BusFault_Handler,
        UsageFault_Handler,
        nullptr, nullptr, nullptr, nullptr,  // reserved
        Default_Handler,  // SVCall
        Default_Handler,  // DebugMonitor
        nullptr,          // reserved
        PendSV_Handler,
        SysTick_Handler,
    },
};

}  // namespace

// Naked, so the compiler emits nothing before the CPACR write: with the
// hard-float ABI any compiled code may use s-registers, which fault (NOCP
// UsageFault) until CP10/CP11 are enabled.
extern "C" [[gnu::naked, noreturn]] void Reset_Handler() {
  asm volatile(
      "ldr r0, =0xE000ED88   \n"  // SCB->CPACR
      "ldr r1, [r0]          \n"
      "orr r1, r1, #0xF00000 \n"  // CP10, CP11: full access
      "str r1, [r0]          \n"
      "dsb                   \n"
      "isb                   \n"
      "b kneectl_fw_start    \n"
      ".ltorg                \n");
}

extern "C" [[noreturn]] void kneectl_fw_start() {
  const std::uint32_t* src = &__data_load;
  for (std::uint32_t* dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = &__bss_start; dst < &__bss_end;) *dst++ = 0;
  for (const InitFunction* f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (const InitFunction* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  const int status = kneectl_fw_main();
#if defined(KNEECTL_FW_SEMIHOSTING)
  kneectl_fw::semihosting::exit(status);
#else
  static_cast<void>(status);
  kneectl_hal_disable_outputs();
  for (;;) asm volatile("wfi");
#endif
}
