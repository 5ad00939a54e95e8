/* Vector table, reset handler and fault handler of the qmpc target runtime. The linker script of
 * the board (mps2-*.ld) places the table at address 0, where the core reads the initial stack
 * pointer and the reset vector, and defines the __qmpc_* symbols used here. */
#include "qmpc_rt.h"

#include <stdint.h>
#include <string.h>

/* Whether the build uses an FPU, taken before the pragma below changes the target. */
#if defined(__ARM_FP)
#define QMPC_RT_FPU 1
#endif

/* Nothing here uses floating point, and the reset handler runs before the FPU is enabled, the
 * fault handler perhaps on a core without one: keep the compiler off the FPU registers, which it
 * could otherwise take for spills. */
#pragma GCC target("general-regs-only")

/* Linker-script symbols: only their addresses have a meaning. */
extern uint32_t __qmpc_stack_bottom[];
extern uint32_t __qmpc_stack_top[];
extern uint32_t __qmpc_data_load[];
extern uint32_t __qmpc_data_start[];
extern uint32_t __qmpc_data_end[];
extern uint32_t __qmpc_bss_start[];
extern uint32_t __qmpc_bss_end[];
typedef void (*qmpc_constructor)(void);
extern const qmpc_constructor __qmpc_init_array_start[];
extern const qmpc_constructor __qmpc_init_array_end[];

int main(void);
void qmpc_reset_handler(void) __attribute__((noreturn));
extern void* __dso_handle;
int __aeabi_atexit(void* object, void (*destructor)(void*), void* dso_handle);
void qmpc_default_handler(void);
void qmpc_rt_fault(const uint32_t* frame) __attribute__((noreturn, used));

/* 16 system exceptions and the 32 interrupts the MPS2 boards of QEMU wire to the NVIC. */
enum { SYSTEM_EXCEPTIONS = 16, BOARD_IRQS = 32 };

/* The initial stack pointer, then the handlers of exceptions 1 (reset) to 47. */
typedef struct {
  uint32_t* stack_top;
  void (*handlers[SYSTEM_EXCEPTIONS + BOARD_IRQS - 1])(void);
} qmpc_vectors;

/* ISO C has no range initialiser: the default entries come in powers of two. */
#define DEFAULT_1 qmpc_default_handler
#define DEFAULT_2 DEFAULT_1, DEFAULT_1
#define DEFAULT_4 DEFAULT_2, DEFAULT_2
#define DEFAULT_8 DEFAULT_4, DEFAULT_4
#define DEFAULT_16 DEFAULT_8, DEFAULT_8

/* Not static: the linker script names it in EXTERN() so that startup.o is taken from the
 * archive although the program never refers to it. */
__attribute__((section(".vectors"), used)) const qmpc_vectors qmpc_vector_table = {
    __qmpc_stack_top,
    /* reset, the 14 other system exceptions, the board's interrupts */
    {qmpc_reset_handler, DEFAULT_8, DEFAULT_4, DEFAULT_2, DEFAULT_16, DEFAULT_16}};

/* Written at the lowest word of the stack region and checked after main: a changed word means
 * the stack grew past its region (below it QEMU maps no RAM, so the overflow is not otherwise
 * seen: the writes vanish and the reads give 0). */
enum { STACK_CANARY = 0x51c0ffee };

static void enable_fpu(void) {
#if defined(QMPC_RT_FPU)
  /* CPACR: full access to the coprocessors 10 and 11 (the FPU), which are off at reset. */
  volatile uint32_t* const cpacr = (volatile uint32_t*)0xe000ed88u;
  *cpacr |= 0xfu << 20;
  __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
}

static void run_constructors(void) {
  for (const qmpc_constructor* c = __qmpc_init_array_start; c != __qmpc_init_array_end; ++c) {
    (*c)();
  }
}

/* C++ registers the destructor of each static object with __aeabi_atexit(object, destructor,
 * &__dso_handle) when constructing it. The program ends with a semihosting exit right after
 * main, where no destructor runs, so there is nothing to register (and newlib's atexit list is
 * not linked). __dso_handle, normally in crtbegin.o (which -nostartfiles leaves out), names the
 * program for that registration. */
void* __dso_handle = 0;

int __aeabi_atexit(void* object, void (*destructor)(void*), void* dso_handle) {
  (void)object;
  (void)destructor;
  (void)dso_handle;
  return 0;
}

void qmpc_reset_handler(void) {
  memcpy(__qmpc_data_start, __qmpc_data_load,
         (size_t)((uintptr_t)__qmpc_data_end - (uintptr_t)__qmpc_data_start));
  memset(__qmpc_bss_start, 0, (size_t)((uintptr_t)__qmpc_bss_end - (uintptr_t)__qmpc_bss_start));
  __qmpc_stack_bottom[0] = STACK_CANARY;
  enable_fpu();
  run_constructors();
  const int code = main();
  if (__qmpc_stack_bottom[0] != STACK_CANARY) {
    qmpc_rt_write_str("qmpc_rt: stack overflow (raise __qmpc_stack_size)\n");
    qmpc_rt_exit(QMPC_RT_EXIT_STACK_OVERFLOW);
  }
  qmpc_rt_exit(code);
}

/* Every exception but reset comes here. Naked, so that sp is still the exception frame (the
 * runtime uses only the main stack); the branch through a register reaches qmpc_rt_fault
 * wherever it is, also on ARMv6-M whose 16-bit b reaches only +-2 KB. */
__attribute__((naked)) void qmpc_default_handler(void) {
  __asm__ volatile("mov r0, sp\n\t"
                   "ldr r1, =qmpc_rt_fault\n\t"
                   "bx r1\n\t"
                   ".ltorg");
}

static const char* exception_name(unsigned number) {
  static const char* const names[SYSTEM_EXCEPTIONS] = {
      [2] = "NMI",           [3] = "HardFault",  [4] = "MemManage",
      [5] = "BusFault",      [6] = "UsageFault", [11] = "SVCall",
      [12] = "DebugMonitor", [14] = "PendSV",    [15] = "SysTick"};
  if (number >= SYSTEM_EXCEPTIONS) return "IRQ";
  return names[number] != 0 ? names[number] : "reserved exception";
}

/* frame: r0, r1, r2, r3, r12, lr, pc, xpsr as the core stacked them on exception entry. */
void qmpc_rt_fault(const uint32_t* frame) {
  uint32_t ipsr;
  __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
  const unsigned number = ipsr & 0x1ffu;
  qmpc_rt_write_str("qmpc_rt: unexpected ");
  qmpc_rt_write_str(exception_name(number));
  qmpc_rt_write_str(" (exception ");
  qmpc_rt_write_uint(number);
  qmpc_rt_write_str(") at pc=");
  qmpc_rt_write_hex32(frame[6]);
  qmpc_rt_write_str("\n");
  qmpc_rt_exit(QMPC_RT_EXIT_FAULT_BASE + (int)number);
}
