/* Output and exit for the bare-metal example: Arm semihosting on the target
 * (semihosting.c), stdio on the host (host/semihosting_host.c), so the same
 * replay_target.c runs on both and their outputs can be compared word by word. */
#ifndef SEMIHOSTING_H
#define SEMIHOSTING_H

/* Write a NUL-terminated string to the debugger's (QEMU's) console: SYS_WRITE0. */
void sh_write0(const char* text);
/* End the program: SYS_EXIT with ApplicationExit (status 0) or RunTimeError. */
void sh_exit(int status);

#endif
