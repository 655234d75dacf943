# Build the generated controller (codegen/generate.py --out DIR) as static libraries
# and the example programs, on the host and for the Cortex-M4F (MPS2-AN386, QEMU).
#
#   python codegen/generate.py --out codegen/out/smehs --precision float
#   make -C codegen GEN=out/smehs            # host library + replay example
#   make -C codegen GEN=out/smehs run-arm    # bare-metal replay under qemu-system-arm
#
# Targets: lib plant-lib replay sil bench fuzz fuzz-plain replay-target arm-lib arm run-arm
# clean. fuzz is sanitized (ASan+UBSan); fuzz-plain is the same driver for valgrind.
# GEN is the generated folder (holds codegen.mk); BUILD receives all outputs.

HERE := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
GEN ?= out/smehs
GEN := $(abspath $(GEN))
include $(GEN)/codegen.mk
BUILD ?= build/$(PREFIX)-$(PRECISION)
BUILD := $(abspath $(BUILD))
# Folder holding input_sequence.h for the replay-target programs
SEQ ?= $(GEN)
SEQ := $(abspath $(SEQ))

# WARN, OPT and ARM_FLAGS come from $(GEN)/codegen.mk: the Python toolkit's one flag set.
CC ?= gcc
AR ?= ar
ARM_CC ?= arm-none-eabi-gcc
ARM_AR ?= arm-none-eabi-ar
ARM_LDFLAGS := -nostartfiles -specs=nano.specs -specs=nosys.specs -Wl,--gc-sections \
  -T $(HERE)/mps2_an386/mps2_an386.ld
SANITIZE := -fsanitize=address,undefined,float-divide-by-zero,float-cast-overflow \
  -fno-sanitize-recover=all -fno-omit-frame-pointer -g
QEMU ?= qemu-system-arm
QEMU_TIMEOUT ?= 120

CTRL_SRC := $(addprefix $(GEN)/,$(CONTROLLER_SOURCES))
PLANT_SRC := $(addprefix $(GEN)/,$(PLANT_SOURCES))
HOST_OBJ := $(patsubst $(GEN)/%.c,$(BUILD)/host/%.o,$(CTRL_SRC))
PLANT_OBJ := $(patsubst $(GEN)/%.c,$(BUILD)/host/%.o,$(PLANT_SRC))
ARM_OBJ := $(patsubst $(GEN)/%.c,$(BUILD)/arm/%.o,$(CTRL_SRC))
INC := -I$(GEN) -I$(HERE)/mps2_an386

.PHONY: all lib plant-lib replay sil bench fuzz fuzz-plain replay-target arm-lib arm run-arm clean

all: lib replay

lib: $(BUILD)/host/lib$(PREFIX).a
plant-lib: $(BUILD)/host/lib$(PREFIX)_plant.a
replay: $(BUILD)/host/replay
sil: $(BUILD)/host/sil
bench: $(BUILD)/host/bench
fuzz: $(BUILD)/host/fuzz
fuzz-plain: $(BUILD)/host/fuzz_plain
replay-target: $(BUILD)/host/replay_target
arm-lib: $(BUILD)/arm/lib$(PREFIX).a
arm: $(BUILD)/arm/replay_target.elf

$(BUILD)/host/%.o: $(GEN)/%.c | $(BUILD)/host
	$(CC) $(WARN) $(OPT) -fstack-usage $(INC) -c $< -o $@

$(BUILD)/arm/%.o: $(GEN)/%.c | $(BUILD)/arm
	$(ARM_CC) $(WARN) $(ARM_FLAGS) $(OPT) -ffunction-sections -fdata-sections \
	  -fstack-usage $(INC) -c $< -o $@

$(BUILD)/host/lib$(PREFIX).a: $(HOST_OBJ)
	$(AR) rcs $@ $^

$(BUILD)/host/lib$(PREFIX)_plant.a: $(PLANT_OBJ)
	$(AR) rcs $@ $^

$(BUILD)/arm/lib$(PREFIX).a: $(ARM_OBJ)
	$(ARM_AR) rcs $@ $^

$(BUILD)/host/replay: $(GEN)/replay.c $(BUILD)/host/lib$(PREFIX).a
	$(CC) $(WARN) $(OPT) $(INC) $< -L$(BUILD)/host -l$(PREFIX) -lm -o $@

$(BUILD)/host/sil: $(HERE)/host/sil.c $(BUILD)/host/lib$(PREFIX).a \
    $(BUILD)/host/lib$(PREFIX)_plant.a
	$(CC) $(WARN) $(OPT) $(INC) $< -L$(BUILD)/host -l$(PREFIX) -l$(PREFIX)_plant -lm -o $@

$(BUILD)/host/bench: $(HERE)/host/bench.c $(BUILD)/host/lib$(PREFIX).a
	$(CC) $(WARN) $(OPT) $(INC) $< -L$(BUILD)/host -l$(PREFIX) -lm -o $@

# Sanitized build: the controller sources are compiled into the driver with the flags.
$(BUILD)/host/fuzz: $(HERE)/host/fuzz.c $(CTRL_SRC) | $(BUILD)/host
	$(CC) $(WARN) -O1 $(SANITIZE) $(INC) $(HERE)/host/fuzz.c $(CTRL_SRC) -lm -o $@

$(BUILD)/host/fuzz_plain: $(HERE)/host/fuzz.c $(BUILD)/host/lib$(PREFIX).a
	$(CC) $(WARN) $(OPT) -g $(INC) $< -L$(BUILD)/host -l$(PREFIX) -lm -o $@

$(BUILD)/host/replay_target: $(HERE)/mps2_an386/replay_target.c \
    $(HERE)/host/semihosting_host.c $(SEQ)/input_sequence.h $(BUILD)/host/lib$(PREFIX).a
	$(CC) $(WARN) $(OPT) $(INC) -I$(SEQ) $(HERE)/mps2_an386/replay_target.c \
	  $(HERE)/host/semihosting_host.c -L$(BUILD)/host -l$(PREFIX) -lm -o $@

$(BUILD)/arm/replay_target.elf: $(HERE)/mps2_an386/replay_target.c \
    $(HERE)/mps2_an386/startup.c $(HERE)/mps2_an386/semihosting.c \
    $(SEQ)/input_sequence.h $(BUILD)/arm/lib$(PREFIX).a
	$(ARM_CC) $(WARN) $(ARM_FLAGS) $(OPT) $(INC) -I$(SEQ) \
	  $(HERE)/mps2_an386/replay_target.c $(HERE)/mps2_an386/startup.c \
	  $(HERE)/mps2_an386/semihosting.c $(ARM_LDFLAGS) -L$(BUILD)/arm -l$(PREFIX) -lm \
	  -Wl,-Map=$(BUILD)/arm/replay_target.map -o $@

run-arm: $(BUILD)/arm/replay_target.elf
	timeout $(QEMU_TIMEOUT) $(QEMU) -M mps2-an386 -cpu cortex-m4 -nographic \
	  -monitor none -serial null -semihosting-config enable=on,target=native \
	  -kernel $<

$(BUILD)/host $(BUILD)/arm:
	mkdir -p $@

clean:
	rm -rf $(BUILD)
