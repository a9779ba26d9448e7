# WBRD firmware: portable core (core/), ports (port/), host tests (test/).
#   make test       host unit tests of the core: golden vectors, fuzz, rules (gcc + cmocka)
#   make tm4c1294   build/tm4c1294/wbrd_fw.elf + .bin + size report (EK-TM4C1294XL)
#   make qemu       build/lm3s6965/wbrd_fw.elf (QEMU lm3s6965evb)
#   make qemu-test  the conformance suite and the bridge's fault tests, each against the Python
#                   board core and the firmware in QEMU (tests/firmware, tests/bridge/test_bridge_faults.py)
#   HIL=1           (with qemu / tm4c1294) a HIL build: it accepts the HIL sensor frame (a twin's
#                   cup vacuum and e-stop loop; protocol.py), reports it in telemetry status bit 7,
#                   into build/lm3s6965-hil/, build/tm4c1294-hil/. Without it the frame is refused.
#   make flash      lm4flash the TM4C1294 image onto an EK-TM4C1294XL (FLASH_DRY_RUN=1: print the command)
# The board constants come from config/bridge.yaml (section wbrd_board): tools/gen_config.py
# writes them into $(BUILD)/wbrd_config.h, never committed, with the build identity the info
# frame reports (BUILD_ID: git describe of the source; rewritten only when it changes).
BUILD ?= build
ROOT := $(abspath ..)
PYTHON ?= python3
CONFIG := $(BUILD)/wbrd_config.h
BUILD_ID ?= $(shell git -C $(ROOT) describe --always --dirty 2>/dev/null || echo unknown)
CORE_SRC := core/crc16.c core/frame.c core/board.c core/estop.c core/vacuum_model.c
APP_SRC := core/app.c port/cortexm/startup.c port/cortexm/main.c port/cortexm/uart0.c port/cortexm/systick.c \
  port/cortexm/hal_cortexm.c port/cortexm/wdt0.c port/cortexm/reset_note.c
HIL_DEF := $(if $(filter 1,$(HIL)),-DWBRD_HIL)
HIL_DIR := $(if $(filter 1,$(HIL)),-hil)
WARN := -std=c11 -Wall -Wextra -Werror -Wshadow -Wconversion -Wno-sign-conversion

CROSS := arm-none-eabi-
ARM_COMMON := -mthumb -Os -ffunction-sections -fdata-sections -nostartfiles --specs=nano.specs -Icore -Iport/cortexm \
  -I$(BUILD) $(WARN)
M4F := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard
M3 := -mcpu=cortex-m3 -mfloat-abi=soft

.PHONY: all test tm4c1294 qemu hil qemu-test flash clean FORCE
all: test tm4c1294 qemu hil

# the HIL builds of both images (build/*-hil/): the graph tests walk the QEMU one
hil:
ifneq ($(HIL),1)
	$(MAKE) qemu tm4c1294 HIL=1
endif

# FORCE: the build identity changes with every commit; gen_config.py keeps the file (and its
# timestamp) when its text is unchanged, so nothing rebuilds for nothing.
$(CONFIG): $(ROOT)/config/bridge.yaml tools/gen_config.py FORCE | $(BUILD)/host
	$(PYTHON) tools/gen_config.py $(ROOT)/config/bridge.yaml $@ "$(BUILD_ID)"
FORCE:

# ---------------------------------------------------------------- host tests
HOST_CFLAGS := -O2 -g $(WARN) -Icore -I$(BUILD) -fsanitize=address,undefined -fno-sanitize-recover=all
$(BUILD)/host/test_core: test/test_core.c $(CORE_SRC) core/*.h $(CONFIG) | $(BUILD)/host
	gcc $(HOST_CFLAGS) -o $@ test/test_core.c $(CORE_SRC) -lcmocka
$(BUILD)/host/wbrd_decode: test/wbrd_decode.c $(CORE_SRC) core/*.h $(CONFIG) | $(BUILD)/host
	gcc $(HOST_CFLAGS) -o $@ test/wbrd_decode.c $(CORE_SRC)
test: $(BUILD)/host/test_core $(BUILD)/host/wbrd_decode
	$(BUILD)/host/test_core test/golden_frames.txt

# ---------------------------------------------------------------- TM4C1294
TM4C := $(BUILD)/tm4c1294$(HIL_DIR)
TM4C_SRC := $(CORE_SRC) $(APP_SRC) port/tm4c1294/hal_tm4c1294.c
$(TM4C)/wbrd_fw.elf: $(TM4C_SRC) core/*.h port/cortexm/*.h port/tm4c1294/*.h port/tm4c1294/tm4c1294.ld port/cortexm/sections.ld \
  $(CONFIG) | $(TM4C)
	$(CROSS)gcc $(ARM_COMMON) $(M4F) $(HIL_DEF) -Iport/tm4c1294 -Wl,--gc-sections -Wl,-Map,$(TM4C)/wbrd_fw.map \
	  -Lport/cortexm -T port/tm4c1294/tm4c1294.ld -o $@ $(TM4C_SRC) -lgcc
tm4c1294: $(TM4C)/wbrd_fw.elf
	$(CROSS)objcopy -O binary $< $(TM4C)/wbrd_fw.bin
	$(CROSS)size $< | tee $(TM4C)/size.txt
	@awk 'NR == 2 { t = $$1 + $$2; printf "text + data = %d bytes (limit 32768)\n", t; if (t >= 32768) exit 1 }' $(TM4C)/size.txt

# ---------------------------------------------------------------- QEMU lm3s6965evb
LM3S := $(BUILD)/lm3s6965$(HIL_DIR)
LM3S_SRC := $(CORE_SRC) $(APP_SRC) port/lm3s6965/hal_lm3s6965.c
# WBRD_TEST_HOOKS: the test frame (fault and hang injection) exists in this QEMU image only.
$(LM3S)/wbrd_fw.elf: $(LM3S_SRC) core/*.h port/cortexm/*.h port/lm3s6965/lm3s6965.ld port/cortexm/sections.ld \
  $(CONFIG) | $(LM3S)
	$(CROSS)gcc $(ARM_COMMON) $(M3) $(HIL_DEF) -DWBRD_TEST_HOOKS -Wl,--gc-sections -Lport/cortexm -T port/lm3s6965/lm3s6965.ld -o $@ $(LM3S_SRC) -lgcc
	$(CROSS)size $@
qemu: $(LM3S)/wbrd_fw.elf
qemu-test: qemu hil $(BUILD)/host/wbrd_decode
	cd $(ROOT) && WBRD_REQUIRE_FIRMWARE=1 bash scripts/test.sh tests/firmware tests/bridge/test_bridge_faults.py -q -s

# ---------------------------------------------------------------- flash (EK-TM4C1294XL over its ICDI)
# lm4flash (Debian lm4flash) writes the .bin at address 0 over the debug USB; the udev rule
# udev/61-ek-tm4c1294xl-icdi.rules (installed by scripts/setup_firmware.sh) lets a non-root
# user open the ICDI (1cbe:00fd). FLASH_DRY_RUN=1 prints the command instead.
ICDI_VID := 1cbe
ICDI_PID := 00fd
FLASH_CMD := lm4flash -v $(abspath $(TM4C))/wbrd_fw.bin
flash: tm4c1294
ifeq ($(FLASH_DRY_RUN),1)
	@echo "$(FLASH_CMD)"
else
	@command -v lm4flash >/dev/null || { echo "flash: lm4flash is not installed (bash scripts/setup_firmware.sh)" >&2; exit 1; }
	@found=; for d in /sys/bus/usb/devices/*; do \
	  [ "$$(cat $$d/idVendor 2>/dev/null)" = $(ICDI_VID) ] && [ "$$(cat $$d/idProduct 2>/dev/null)" = $(ICDI_PID) ] && found=1; \
	done; [ -n "$$found" ] || { echo "flash: no EK-TM4C1294XL connected (no USB device $(ICDI_VID):$(ICDI_PID)): plug its DEBUG USB port into this PC" >&2; exit 1; }
	$(FLASH_CMD)
endif

$(BUILD)/host $(TM4C) $(LM3S):
	mkdir -p $@
clean:
	rm -rf $(BUILD)
