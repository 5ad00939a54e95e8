/* The demonstration program of the target runtime and the counting plugin (run_demo.cmake).
 *
 * Interval 0 is written in assembly, so that its instruction count does not depend on the
 * compiler: counted are the instructions after qmpc_marker_begin returns up to the call of
 * qmpc_marker_end included:
 *   ldr r4, =1000 (or mov.w)             1
 *   1: subs r4, r4, #1 / bne 1b          2 per iteration
 *   movs r0, #0 / bl qmpc_marker_end     2
 * that is 3 + 2 * 1000 = 2003 (run_demo.cmake checks this number).
 *
 * Interval 1 multiplies floats and doubles: on a core without an FPU for the type the compiler
 * calls libgcc (__aeabi_fmul, __aeabi_dmul), on the Cortex-M4F it issues vmul.f32 for floats and
 * still calls __aeabi_dmul for doubles (its FPU is single precision only), on the Cortex-M7
 * vmul.f32 and vmul.f64.
 *
 * Prints the products' bits and "ok" when they are right, exits 0; 1 otherwise. */
#include "qmpc_rt.h"

#include <stdint.h>
#include <string.h>

/* Keeps r4 and lr as the procedure call standard asks. Every instruction exists on ARMv6-M too,
 * in unified syntax (GCC reads inline assembly for Thumb-1 in the old divided syntax unless
 * told). The loop count is a literal: the assembler loads it with one ldr, or with one mov.w
 * where Thumb-2 can encode it. */
__attribute__((naked, noinline)) static void counted_loop(void) {
  __asm__ volatile(".syntax unified\n\t"
                   "push {r4, lr}\n\t"
                   "movs r0, #0\n\t"
                   "bl qmpc_marker_begin\n\t"
                   "ldr r4, =1000\n\t"
                   "1: subs r4, r4, #1\n\t"
                   "bne 1b\n\t"
                   "movs r0, #0\n\t"
                   "bl qmpc_marker_end\n\t"
                   "pop {r4, pc}\n\t"
                   ".ltorg");
}

/* Volatile, so that the compiler computes the products at run time. */
static volatile float float_a = 1.5f;
static volatile float float_b = 2.25f;
static volatile double double_a = 1.25;
static volatile double double_b = -3.5;

static uint32_t float_bits(float value) {
  uint32_t bits;
  memcpy(&bits, &value, sizeof bits);
  return bits;
}

static uint64_t double_bits(double value) {
  uint64_t bits;
  memcpy(&bits, &value, sizeof bits);
  return bits;
}

int main(void) {
  counted_loop();

  qmpc_marker_begin(1);
  const float float_product = float_a * float_b;
  const double double_product = double_a * double_b;
  qmpc_marker_end(1);

  const uint32_t f = float_bits(float_product);
  const uint64_t d = double_bits(double_product);
  qmpc_rt_write_str("float ");
  qmpc_rt_write_hex32(f);
  qmpc_rt_write_str(" double ");
  qmpc_rt_write_hex32((unsigned)(d >> 32));
  qmpc_rt_write_str(" ");
  qmpc_rt_write_hex32((unsigned)d);
  qmpc_rt_write_str("\n");
  /* 1.5 * 2.25 = 3.375 = 0x40580000; 1.25 * -3.5 = -4.375 = 0xc011800000000000 */
  if (f != 0x40580000u || d != 0xc011800000000000u) return 1;
  qmpc_rt_write_str("ok\n");
  return 0;
}
