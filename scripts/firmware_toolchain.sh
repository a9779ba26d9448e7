#!/usr/bin/env bash
# The firmware toolchain gate of scripts/test.sh: installs what is missing (scripts/setup_firmware.sh,
# as root), then checks that the commands the firmware build and the QEMU suite run are on PATH
# (arm-none-eabi-gcc, arm-none-eabi-objcopy, arm-none-eabi-size, qemu-system-arm, gcc, make) and
# that cmocka's header is there.
#   exit 0  ready: the firmware tests must run (scripts/test.sh sets WBRD_REQUIRE_FIRMWARE=1)
#   exit 1  missing, and skips are allowed (not CI): the firmware tests will skip, said on stderr
#   exit 3  missing under CI=true (or WBRD_NO_SKIPS=1): CI fails here, naming what is missing
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
strict=0
[[ "${CI:-}" == "true" || "${WBRD_NO_SKIPS:-}" == "1" ]] && strict=1
missing=()
if ! bash "$ROOT/scripts/setup_firmware.sh"; then
  missing+=("Debian packages (scripts/setup_firmware.sh failed, see above)")
fi
for c in arm-none-eabi-gcc arm-none-eabi-objcopy arm-none-eabi-size qemu-system-arm gcc make; do
  command -v "$c" >/dev/null 2>&1 || missing+=("$c")
done
[[ -f /usr/include/cmocka.h ]] || missing+=("cmocka.h (libcmocka-dev)")
if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi
if [[ $strict -eq 1 ]]; then
  echo "[test] FAIL: CI requires the firmware toolchain; missing: ${missing[*]}." >&2
  echo "[test] Install it as root with: bash scripts/setup_firmware.sh" >&2
  exit 3
fi
echo "[test] firmware toolchain missing (${missing[*]}): the firmware tests are skipped" >&2
echo "[test] (CI=true or WBRD_NO_SKIPS=1 makes this a failure)" >&2
exit 1
