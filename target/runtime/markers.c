/* The measurement markers. The QEMU plugin recognises them by symbol name and address, so each
 * must stay a real, separate function: noinline keeps the calls, noipa keeps GCC from cloning
 * the functions or folding the two into one (identical-code folding would turn one into a jump to
 * the other), and each stores to its own volatile variable so that the bodies differ and cannot
 * be removed. The empty asm is a compiler barrier: memory operations of the measured code are
 * not moved across a marker call. */
#include "qmpc_rt.h"

static volatile unsigned begin_id;
static volatile unsigned end_id;

__attribute__((noinline, noipa, used)) void qmpc_marker_begin(unsigned id) {
  __asm__ volatile("" ::: "memory");
  begin_id = id;
}

__attribute__((noinline, noipa, used)) void qmpc_marker_end(unsigned id) {
  end_id = id;
  __asm__ volatile("" ::: "memory");
}
