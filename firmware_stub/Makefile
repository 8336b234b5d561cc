# Firmware stub for the STM32F103ZET6: `make` builds build/parr_firmware.elf and .bin and prints their size.
# GEN is the folder of the generated parr_kinematics.[ch]; BUILD where the artefacts go (both overridable).
CROSS  ?= arm-none-eabi-
CC     := $(CROSS)gcc
OBJCOPY:= $(CROSS)objcopy
SIZE   := $(CROSS)size
GEN    ?= generated
BUILD  ?= build

ARCH    := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
WARN    := -Wall -Wextra -Wconversion -Wsign-conversion -pedantic -Werror
CFLAGS  := $(ARCH) -O2 -std=c99 $(WARN) -ffunction-sections -fdata-sections -fstack-usage -I$(GEN) -I.
LDFLAGS := $(ARCH) --specs=nano.specs -nostartfiles -Wl,--gc-sections -L. -T stm32f103zet6.ld -Wl,-Map=$(BUILD)/parr_firmware.map

SRCS := startup.c main.c exercise.c $(GEN)/parr_kinematics.c
OBJS := $(patsubst %.c,$(BUILD)/%.o,$(notdir $(SRCS)))

.PHONY: all clean
all: $(BUILD)/parr_firmware.bin
	@$(SIZE) $(BUILD)/parr_firmware.elf
	@echo "$(BUILD)/parr_firmware.bin: $$(wc -c < $(BUILD)/parr_firmware.bin) bytes"

vpath %.c . $(GEN)

$(BUILD)/%.o: %.c $(GEN)/parr_kinematics.h exercise.h | $(BUILD)
	$(CC) $(CFLAGS) -c $< -o $@

$(BUILD)/parr_firmware.elf: $(OBJS) stm32f103zet6.ld sections.ld
	$(CC) $(LDFLAGS) $(OBJS) -lm -o $@

$(BUILD)/parr_firmware.bin: $(BUILD)/parr_firmware.elf
	$(OBJCOPY) -O binary $< $@

$(BUILD):
	mkdir -p $@

clean:
	rm -rf $(BUILD)
