// ARM semihosting (the "Semihosting for AArch32 and AArch64" spec): on
// M-profile a call is `bkpt 0xAB` with the operation in r0 and its argument
// in r1. QEMU implements it with -semihosting-config enable=on,target=native.
// Only what the firmware needs: console output and exit with a status.
#pragma once

#include <cstdint>

namespace kneectl_fw::semihosting {

inline constexpr std::uint32_t sys_writec = 0x03;         // r1 → one char
inline constexpr std::uint32_t sys_write0 = 0x04;         // r1 → NUL-terminated string
inline constexpr std::uint32_t sys_exit = 0x18;           // r1 = reason (AArch32: a value, not a block)
inline constexpr std::uint32_t sys_exit_extended = 0x20;  // r1 → {reason, status}
inline constexpr std::uint32_t adp_stopped_application_exit = 0x20026;

inline std::uint32_t call(std::uint32_t op, const void* arg) noexcept {
  register std::uint32_t r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

inline void write_char(char c) noexcept { call(sys_writec, &c); }
inline void write(const char* s) noexcept { call(sys_write0, s); }

// Ends the emulation. On AArch32, SYS_EXIT carries only the reason, which QEMU
// maps to status 0 (ApplicationExit) or 1 (anything else); SYS_EXIT_EXTENDED
// carries the status itself, so a failing run reports its own code.
[[noreturn]] inline void exit(int status) noexcept {
  if (status == 0) {
    call(sys_exit, reinterpret_cast<const void*>(adp_stopped_application_exit));
  } else {
    const std::uint32_t block[2] = {adp_stopped_application_exit, static_cast<std::uint32_t>(status)};
    call(sys_exit_extended, block);
  }
  for (;;) asm volatile("wfi");  // not reached under a semihosting host
}

}  // namespace kneectl_fw::semihosting
