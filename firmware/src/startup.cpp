// Minimal Cortex-M4F start-up for QEMU mps2-an386: vector table, FPU enable
// before any floating-point instruction, .data copy, .bss zero, C++ static
// constructors, kneectl_fw_main(), then the exit status goes to the host by semihosting.
// Faults print their name and exit with status 2 instead of hanging.
#include <cstddef>
#include <cstdint>

#include "semihosting.hpp"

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
}

namespace {

[[noreturn]] void fault(const char* name) noexcept {
  kneectl_fw::semihosting::write("FAULT ");
  kneectl_fw::semihosting::write(name);
  kneectl_fw::semihosting::write("\n");
  kneectl_fw::semihosting::exit(2);
}

extern "C" [[noreturn]] void NMI_Handler() { fault("NMI"); }
extern "C" [[noreturn]] void HardFault_Handler() { fault("HardFault"); }
extern "C" [[noreturn]] void MemManage_Handler() { fault("MemManage"); }
extern "C" [[noreturn]] void BusFault_Handler() { fault("BusFault"); }
extern "C" [[noreturn]] void UsageFault_Handler() { fault("UsageFault"); }
extern "C" [[noreturn]] void Default_Handler() { fault("unexpected interrupt"); }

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
        Default_Handler,  // PendSV
        Default_Handler,  // SysTick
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
  kneectl_fw::semihosting::exit(kneectl_fw_main());
}
