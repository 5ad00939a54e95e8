/* Console output and exit through Arm semihosting (the "Semihosting for AArch32 and AArch64"
 * specification): on M-profile a call is `bkpt 0xab` with the operation in r0 and a pointer to
 * its argument block in r1; the result comes back in r0. QEMU answers the calls when started with
 * -semihosting. */
#include "qmpc_rt.h"

#include <stdint.h>

/* The fault handler prints through these functions, also when a program built for an FPU runs
 * on a core without one: they must not use FPU registers, which the compiler would otherwise
 * take for spills. For the same reason they call no C library function (newlib's strlen for
 * ARMv7E-M uses DSP instructions that the Cortex-M3 lacks). */
#pragma GCC target("general-regs-only")

enum semihost_operation {
  SYS_OPEN = 0x01,
  SYS_WRITE = 0x05,
  SYS_EXIT_EXTENDED = 0x20,
};

/* SYS_OPEN of the special file ":tt" in mode 4 ("w") gives the console's standard output. */
enum { OPEN_MODE_WRITE = 4 };
/* The reason code of SYS_EXIT_EXTENDED meaning a normal exit; its second word is the status. */
enum { ADP_STOPPED_APPLICATION_EXIT = 0x20026 };

/* parameter: the operation's argument block. */
static int semihost_call(enum semihost_operation operation, const void* parameter) {
  register int r0 __asm__("r0") = (int)operation;
  register const void* r1 __asm__("r1") = parameter;
  /* The host reads the memory r1 points to: the clobber keeps it written before the call. */
  __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

/* The handle of standard output, opened on first use. 0 means "not open yet": SYS_OPEN never
 * returns 0 for success, and .bss is zero even before the reset handler has cleared it. */
static int stdout_handle;

static uintptr_t console(void) {
  if (stdout_handle == 0) {
    static const char name[] = ":tt";
    const uintptr_t arguments[3] = {(uintptr_t)name, OPEN_MODE_WRITE, sizeof name - 1};
    stdout_handle = semihost_call(SYS_OPEN, arguments);
  }
  return (uintptr_t)stdout_handle;
}

void qmpc_rt_write(const char* text, unsigned length) {
  const uintptr_t arguments[3] = {console(), (uintptr_t)text, length};
  semihost_call(SYS_WRITE, arguments);
}

void qmpc_rt_write_str(const char* text) {
  /* Read through volatile, or GCC turns the loop into a call of strlen. (SYS_WRITE0, which
   * needs no length, is no way out: QEMU writes it to standard error, not to the console.) */
  const volatile char* const characters = text;
  unsigned length = 0;
  while (characters[length] != '\0') ++length;
  qmpc_rt_write(text, length);
}

void qmpc_rt_write_hex32(unsigned value) {
  static const char digits[] = "0123456789abcdef";
  char text[10] = {'0', 'x'};
  for (unsigned i = 0; i < 8; ++i) text[9 - i] = digits[(value >> (4 * i)) & 0xfu];
  qmpc_rt_write(text, sizeof text);
}

void qmpc_rt_write_uint(unsigned value) {
  char text[10]; /* 4294967295 has 10 digits */
  unsigned start = sizeof text;
  do {
    text[--start] = (char)('0' + value % 10);
    value /= 10;
  } while (value != 0);
  qmpc_rt_write(text + start, (unsigned)sizeof text - start);
}

void qmpc_rt_exit(int code) {
  /* SYS_EXIT (0x18) cannot pass a status on AArch32; SYS_EXIT_EXTENDED can. */
  const uintptr_t arguments[2] = {ADP_STOPPED_APPLICATION_EXIT, (uintptr_t)code};
  semihost_call(SYS_EXIT_EXTENDED, arguments);
  /* Only reached when no semihosting host answered: there is nowhere to return to. */
  for (;;) {
  }
}
