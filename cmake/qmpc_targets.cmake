# The microcontrollers qmpc builds the online step for, with Debian's arm-none-eabi-gcc: the
# FPU flags of each, and the base flags every target build uses (no exceptions, no RTTI, no
# contraction, as on the host).
set(QMPC_TARGETS cortex-m0plus cortex-m3 cortex-m4f cortex-m7)
set(QMPC_TARGET_FLAGS_cortex-m0plus -mcpu=cortex-m0plus -mthumb -mfloat-abi=soft)
set(QMPC_TARGET_FLAGS_cortex-m3 -mcpu=cortex-m3 -mthumb -mfloat-abi=soft)
set(QMPC_TARGET_FLAGS_cortex-m4f -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard)
set(QMPC_TARGET_FLAGS_cortex-m7 -mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard)
set(QMPC_TARGET_BASE_FLAGS -std=c++20 -O2 -fno-exceptions -fno-rtti -fno-threadsafe-statics
    -ffunction-sections -fdata-sections -ffp-contract=off)
set(QMPC_TARGET_WARNINGS -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow -Werror)
