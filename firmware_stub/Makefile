# Firmware stub for the STM32F1: `make` builds $(BUILD)/parr_firmware.elf and .bin and prints their size.
#
#   BOARD=stm32f103zet6      the PARR controller (default): 512 KiB flash, 64 KiB RAM; linker script $(BOARD).ld
#   BOARD=stm32vldiscovery   STM32F100RB: 128 KiB flash, 8 KiB RAM (also QEMU's -M stm32vldiscovery)
#   DEFS="NAME=VALUE ..."    extra -D defines, e.g. DEFS="CORE_CLOCK_HZ=72000000u EXERCISE_SPEED_MDEG_S=5000"
#   OPT=-O2                  optimisation; EXTRA_CFLAGS, EXTRA_LDFLAGS are appended to the compile and link flags;
#   LDLIBS=-lgcc             the libraries (no C library: see below)
#   SELFTEST_TICKS=N         build in the semihosting self-test (selftest.h): run N ticks, report, exit
#   GEN=generated            folder of the generated parr_kinematics.[ch]; BUILD=build, where the artefacts go
#
# `make qemu` builds the self-test for BOARD=stm32vldiscovery into $(BUILD)/qemu and runs it on QEMU.
# Any change of compiler or flags (BOARD and DEFS included) rewrites $(BUILD)/flags.txt, which rebuilds everything.
CROSS   ?= arm-none-eabi-
CC      := $(CROSS)gcc
OBJCOPY := $(CROSS)objcopy
SIZE    := $(CROSS)size
QEMU    ?= qemu-system-arm
GEN     ?= generated
BUILD   ?= build
BOARD   ?= stm32f103zet6
OPT     ?= -O2
DEFS    ?=
EXTRA_CFLAGS  ?=
EXTRA_LDFLAGS ?=
SELFTEST_TICKS ?=
BOARDS  := $(basename $(filter-out sections.ld,$(notdir $(wildcard $(CURDIR)/*.ld))))
LDSCRIPT := $(BOARD).ld

ifeq ($(filter $(BOARD),$(BOARDS)),)
$(error BOARD=$(BOARD) has no linker script $(LDSCRIPT); known boards: $(BOARDS))
endif

SRCS := startup.c main.c exercise.c $(GEN)/parr_kinematics.c
ALL_DEFS := $(DEFS)
ifneq ($(strip $(SELFTEST_TICKS)),)
SRCS += selftest.c
ALL_DEFS += STUB_SELFTEST_TICKS=$(SELFTEST_TICKS)u
endif

ARCH    := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
WARN    := -Wall -Wextra -Wconversion -Wsign-conversion -pedantic -Werror
CFLAGS  := $(ARCH) $(OPT) -std=c99 $(WARN) -ffunction-sections -fdata-sections -fstack-usage -MMD -MP \
           -I$(GEN) -I. $(addprefix -D,$(ALL_DEFS)) $(EXTRA_CFLAGS)
# No C library: the stub calls none, and -nostdlib makes any call to one (a memcpy the compiler invented, say) a
# link error. libgcc only, for helpers the compiler may need. A port that wants newlib's small variant sets
# LDLIBS="--specs=nano.specs -lc_nano -lgcc".
LDFLAGS := $(ARCH) -nostdlib -Wl,--gc-sections -L. -T $(LDSCRIPT) -Wl,-Map=$(BUILD)/parr_firmware.map $(EXTRA_LDFLAGS)
LDLIBS  ?= -lgcc

OBJS  := $(patsubst %.c,$(BUILD)/%.o,$(notdir $(SRCS)))
STAMP := $(BUILD)/flags.txt
FLAGS_ID := $(CC) $(CFLAGS) | $(LDFLAGS) $(LDLIBS)

.PHONY: all clean qemu FORCE
all: $(BUILD)/parr_firmware.bin
	@$(SIZE) $(BUILD)/parr_firmware.elf
	@echo "$(BUILD)/parr_firmware.bin: $$(wc -c < $(BUILD)/parr_firmware.bin) bytes (BOARD=$(BOARD))"

vpath %.c . $(GEN)

# Rewritten only when the flags differ from the last build's, so its date says when they last changed.
$(STAMP): FORCE | $(BUILD)
	@printf '%s\n' '$(subst ','\'',$(FLAGS_ID))' > $@.new; \
	if cmp -s $@.new $@; then rm -f $@.new; else mv -f $@.new $@; fi

$(BUILD)/%.o: %.c $(STAMP) | $(BUILD)
	$(CC) $(CFLAGS) -c $< -o $@

$(BUILD)/parr_firmware.elf: $(OBJS) $(LDSCRIPT) sections.ld $(STAMP)
	$(CC) $(LDFLAGS) $(OBJS) $(LDLIBS) -o $@

$(BUILD)/parr_firmware.bin: $(BUILD)/parr_firmware.elf
	$(OBJCOPY) -O binary $< $@

$(BUILD):
	mkdir -p $@

# QEMU models the STM32F100's core at 24 MHz and no RCC, so the self-test is built for that clock. -icount makes
# the run deterministic: one instruction per 2^5 ns of emulated time, idle time (WFI) skipped. The report goes to
# stdout; the exit status is the self-test's (0 done, 1 exercise fault, 3 fault exception). parr_codegen/target/
# stub.py runs the same command for the tests.
QEMU_TICKS ?= 5000
QEMU_OPTS  ?=
qemu:
	@$(MAKE) --no-print-directory BOARD=stm32vldiscovery BUILD=$(BUILD)/qemu SELFTEST_TICKS=$(QEMU_TICKS) \
	    DEFS="CORE_CLOCK_HZ=24000000u $(DEFS)" GEN=$(GEN)
	$(QEMU) -M stm32vldiscovery -nographic -monitor none -serial none -icount shift=5,sleep=off \
	    -chardev stdio,id=semihost -semihosting-config enable=on,target=native,chardev=semihost $(QEMU_OPTS) \
	    -kernel $(BUILD)/qemu/parr_firmware.elf

-include $(OBJS:.o=.d)

clean:
	rm -rf $(BUILD)
