# WBRD firmware: portable core (core/), ports (port/), host tests (test/).
#   make test       host unit tests of the core: golden vectors, fuzz, rules (gcc + cmocka)
#   make tm4c1294   build/tm4c1294/wbrd_fw.elf + .bin + size report (EK-TM4C1294XL)
#   make qemu       build/lm3s6965/wbrd_fw.elf (QEMU lm3s6965evb)
#   make qemu-test  the conformance suite and the bridge's fault tests, each against the Python
#                   board core and the firmware in QEMU (tests/firmware, tests/test_bridge_faults.py)
BUILD ?= build
ROOT := $(abspath ..)
CORE_SRC := core/crc16.c core/frame.c core/board.c core/vacuum_model.c
APP_SRC := core/app.c port/cortexm/startup.c port/cortexm/main.c port/cortexm/uart0.c port/cortexm/systick.c \
  port/cortexm/hal_cortexm.c
WARN := -std=c11 -Wall -Wextra -Werror -Wshadow -Wconversion -Wno-sign-conversion

CROSS := arm-none-eabi-
ARM_COMMON := -mthumb -Os -ffunction-sections -fdata-sections -nostartfiles --specs=nano.specs -Icore -Iport/cortexm $(WARN)
M4F := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard
M3 := -mcpu=cortex-m3 -mfloat-abi=soft

.PHONY: all test tm4c1294 qemu qemu-test clean
all: test tm4c1294 qemu

# ---------------------------------------------------------------- host tests
HOST_CFLAGS := -O2 -g $(WARN) -Icore -fsanitize=address,undefined -fno-sanitize-recover=all
$(BUILD)/host/test_core: test/test_core.c $(CORE_SRC) core/*.h | $(BUILD)/host
	gcc $(HOST_CFLAGS) -o $@ test/test_core.c $(CORE_SRC) -lcmocka
$(BUILD)/host/wbrd_decode: test/wbrd_decode.c $(CORE_SRC) core/*.h | $(BUILD)/host
	gcc $(HOST_CFLAGS) -o $@ test/wbrd_decode.c $(CORE_SRC)
test: $(BUILD)/host/test_core $(BUILD)/host/wbrd_decode
	$(BUILD)/host/test_core test/golden_frames.txt

# ---------------------------------------------------------------- TM4C1294
TM4C := $(BUILD)/tm4c1294
TM4C_SRC := $(CORE_SRC) $(APP_SRC) port/tm4c1294/hal_tm4c1294.c
$(TM4C)/wbrd_fw.elf: $(TM4C_SRC) core/*.h port/cortexm/*.h port/tm4c1294/*.h port/tm4c1294/tm4c1294.ld port/cortexm/sections.ld | $(TM4C)
	$(CROSS)gcc $(ARM_COMMON) $(M4F) -Iport/tm4c1294 -Wl,--gc-sections -Wl,-Map,$(TM4C)/wbrd_fw.map \
	  -Lport/cortexm -T port/tm4c1294/tm4c1294.ld -o $@ $(TM4C_SRC) -lgcc
tm4c1294: $(TM4C)/wbrd_fw.elf
	$(CROSS)objcopy -O binary $< $(TM4C)/wbrd_fw.bin
	$(CROSS)size $< | tee $(TM4C)/size.txt
	@awk 'NR == 2 { t = $$1 + $$2; printf "text + data = %d bytes (limit 32768)\n", t; if (t >= 32768) exit 1 }' $(TM4C)/size.txt

# ---------------------------------------------------------------- QEMU lm3s6965evb
LM3S := $(BUILD)/lm3s6965
LM3S_SRC := $(CORE_SRC) $(APP_SRC) port/lm3s6965/hal_lm3s6965.c
$(LM3S)/wbrd_fw.elf: $(LM3S_SRC) core/*.h port/cortexm/*.h port/lm3s6965/lm3s6965.ld port/cortexm/sections.ld | $(LM3S)
	$(CROSS)gcc $(ARM_COMMON) $(M3) -Wl,--gc-sections -Lport/cortexm -T port/lm3s6965/lm3s6965.ld -o $@ $(LM3S_SRC) -lgcc
	$(CROSS)size $@
qemu: $(LM3S)/wbrd_fw.elf
qemu-test: qemu $(BUILD)/host/wbrd_decode
	cd $(ROOT) && WBRD_REQUIRE_FIRMWARE=1 bash scripts/test.sh tests/firmware tests/test_bridge_faults.py -q -s

$(BUILD)/host $(TM4C) $(LM3S):
	mkdir -p $@
clean:
	rm -rf $(BUILD)
