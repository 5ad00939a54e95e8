/* qmpc target runtime: start-up, console output, exit and measurement markers for a bare-metal
 * program that runs a controller step on a Cortex-M board emulated by QEMU (mps2-an385,
 * mps2-an386, mps2-an500).
 *
 * The program defines `int main(void)`; the runtime's reset handler initialises memory, enables
 * the FPU when the build uses one, runs static constructors, calls main and ends the program with
 * main's return value as QEMU's exit status. Output and exit go through Arm semihosting, so QEMU
 * must run with -semihosting. Any exception the runtime does not expect (HardFault, ...) prints
 * its name and the faulting pc and exits with QMPC_RT_EXIT_FAULT_BASE + the exception number.
 *
 * The markers bracket the code to be measured: the instruction-counting QEMU plugin
 * (target/plugin/qmpc_count.c) counts what executes from the return of qmpc_marker_begin to the
 * call of the next qmpc_marker_end, and finds the two functions by their symbol names. */
#ifndef QMPC_RT_H
#define QMPC_RT_H

#ifdef __cplusplus
extern "C" {
#endif

/* Exit status of a program stopped by an unexpected exception: this + the exception number
 * (3 HardFault, 4 MemManage, 5 BusFault, 6 UsageFault, 16 + n for IRQ n), at most 175 here. */
#define QMPC_RT_EXIT_FAULT_BASE 128
/* Exit status when main returned but the stack had overflowed its reserved region. */
#define QMPC_RT_EXIT_STACK_OVERFLOW 127

/* Writes length bytes of text (no terminator needed) to QEMU's standard output. */
void qmpc_rt_write(const char* text, unsigned length);
/* Writes a NUL-terminated string. */
void qmpc_rt_write_str(const char* text);
/* Writes value as 0x followed by exactly 8 lower-case hexadecimal digits. */
void qmpc_rt_write_hex32(unsigned value);
/* Writes value in decimal, without leading zeros. */
void qmpc_rt_write_uint(unsigned value);
/* Ends the program: QEMU exits with status code (as the host's exit() keeps it, code & 0xff). */
void qmpc_rt_exit(int code) __attribute__((noreturn));

/* Mark the start and the end of a measured interval. id is stored for a debugger to see; the
 * plugin numbers the intervals in the order they run. The calls are never inlined or removed. */
void qmpc_marker_begin(unsigned id);
void qmpc_marker_end(unsigned id);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_RT_H */
