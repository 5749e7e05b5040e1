// Returns a fixed non-zero status, so a test can prove a failing firmware
// fails under QEMU (semihosting SYS_EXIT_EXTENDED carries the status).
extern "C" int kneectl_fw_main() { return 7; }
