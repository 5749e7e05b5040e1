// The HAL of an image without actuators (fw, fw_ctrl_only, fw_exit_status:
// the controller run in main, no tick, no watchdog): what the fault handlers
// of startup.cpp call. There is nothing to switch off and nobody to tell.
#include "kneectl_fw/hal.h"

extern "C" {
void kneectl_hal_disable_outputs(void) {}
void kneectl_hal_report_fault(uint32_t /*source*/, uint32_t /*code*/) {}
int kneectl_hal_watchdog_fired(void) { return 0; }
}
