# Where each target of qmpc_targets.cmake runs: the QEMU board (QEMU 7.2's MPS2 models) and the
# linker script of that board's memory map (in target/runtime/), and how the runtime's C files
# are compiled. Include qmpc_targets.cmake first.
#
# mps2-an385 takes no CPU but its Cortex-M3 (QEMU 7.2 refuses "-cpu cortex-m0" there: "This
# board can only be used with CPU cortex-m3-arm-cpu"), so the Cortex-M0+ build runs on it as it
# is: ARMv6-M code is a subset of ARMv7-M and executes the same instructions on the M3.
set(QMPC_TARGET_QEMU_MACHINE_cortex-m0plus mps2-an385)
set(QMPC_TARGET_LINKER_SCRIPT_cortex-m0plus mps2-an385.ld)
set(QMPC_TARGET_QEMU_MACHINE_cortex-m3 mps2-an385)
set(QMPC_TARGET_LINKER_SCRIPT_cortex-m3 mps2-an385.ld)
set(QMPC_TARGET_QEMU_MACHINE_cortex-m4f mps2-an386)
set(QMPC_TARGET_LINKER_SCRIPT_cortex-m4f mps2-an386.ld)
set(QMPC_TARGET_QEMU_MACHINE_cortex-m7 mps2-an500)
set(QMPC_TARGET_LINKER_SCRIPT_cortex-m7 mps2-an500.ld)

# C flags of the runtime (and of C programs linked with it): the base flags in C11, without the
# options that exist for C++ only.
set(QMPC_TARGET_C_FLAGS ${QMPC_TARGET_BASE_FLAGS})
list(FILTER QMPC_TARGET_C_FLAGS EXCLUDE REGEX "^-std=|^-fno-rtti$|^-fno-threadsafe-statics$")
list(PREPEND QMPC_TARGET_C_FLAGS -std=c11)

# How a program is linked with the runtime (after its objects and libqmpc_rt.a, with the
# target's flags): -T <target>/qmpc_rt.ld goes with these.
set(QMPC_TARGET_LINK_FLAGS -nostartfiles --specs=nano.specs -Wl,--gc-sections -lc -lgcc)
