// The few registers of QEMU's mps2-an386 (Cortex-M4F, AN386 FPGA image) the
// firmware uses: the Armv7-M system control block and SysTick, and two CMSDK
// APB peripherals, the watchdog and timer 0. Addresses and bit fields from the
// Armv7-M Architecture Reference Manual and the Cortex-M System Design Kit
// documentation for the APB watchdog and timer; QEMU 7.2 maps the watchdog at
// 0x40008000 (interrupt wired to NMI) and timer 0 at 0x40000000, both clocked
// by the 25 MHz system clock.
#pragma once

#include <cstdint>

namespace kneectl_fw::mps2 {

inline constexpr std::uint32_t system_clock_hz = 25'000'000;

inline volatile std::uint32_t& reg(std::uint32_t address) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

// System control block.
inline constexpr std::uint32_t scb_icsr = 0xE000ED04;   // interrupt control and state
inline constexpr std::uint32_t icsr_pendsvset = 1u << 28;
inline constexpr std::uint32_t icsr_pendstset = 1u << 26;  // SysTick pending
inline constexpr std::uint32_t icsr_pendstclr = 1u << 25;
inline constexpr std::uint32_t scb_shpr3 = 0xE000ED20;  // priorities of PendSV [23:16], SysTick [31:24]
inline constexpr std::uint32_t scb_cfsr = 0xE000ED28;   // configurable fault status
inline constexpr std::uint32_t scb_hfsr = 0xE000ED2C;   // hard fault status

// SysTick.
inline constexpr std::uint32_t syst_csr = 0xE000E010;
inline constexpr std::uint32_t syst_rvr = 0xE000E014;
inline constexpr std::uint32_t syst_cvr = 0xE000E018;
inline constexpr std::uint32_t syst_csr_enable = 1u << 0;
inline constexpr std::uint32_t syst_csr_tickint = 1u << 1;
inline constexpr std::uint32_t syst_csr_clksource_cpu = 1u << 2;
inline constexpr std::uint32_t syst_max_reload = 0x00FFFFFF;

// CMSDK APB watchdog.
inline constexpr std::uint32_t wdog_base = 0x40008000;
inline constexpr std::uint32_t wdog_load = wdog_base + 0x000;
inline constexpr std::uint32_t wdog_value = wdog_base + 0x004;
inline constexpr std::uint32_t wdog_control = wdog_base + 0x008;  // bit 0 INTEN, bit 1 RESEN
inline constexpr std::uint32_t wdog_intclr = wdog_base + 0x00C;   // any write: clear interrupt, reload
inline constexpr std::uint32_t wdog_ris = wdog_base + 0x010;
inline constexpr std::uint32_t wdog_mis = wdog_base + 0x014;
inline constexpr std::uint32_t wdog_lock = wdog_base + 0xC00;
inline constexpr std::uint32_t wdog_unlock_key = 0x1ACCE551;
inline constexpr std::uint32_t wdog_control_inten = 1u << 0;
inline constexpr std::uint32_t wdog_control_resen = 1u << 1;

// CMSDK APB timer 0: a 32-bit down counter.
inline constexpr std::uint32_t timer0_base = 0x40000000;
inline constexpr std::uint32_t timer0_ctrl = timer0_base + 0x000;  // bit 0 enable
inline constexpr std::uint32_t timer0_value = timer0_base + 0x004;
inline constexpr std::uint32_t timer0_reload = timer0_base + 0x008;

}  // namespace kneectl_fw::mps2
