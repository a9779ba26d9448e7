#!/usr/bin/env bash
# Firmware toolchain: the Debian packages the firmware/ build, tests and flashing use, and the
# udev rule for the LaunchPad's debug interface.
#   gcc-arm-none-eabi + libnewlib-arm-none-eabi  cross build (TM4C1294, lm3s6965evb)
#   qemu-system-arm                              the lm3s6965evb target of the conformance suite
#   libcmocka-dev                                host unit tests of the C core
#   python3-yaml                                 firmware/tools/gen_config.py (config/bridge.yaml -> C header)
#   lm4flash                                     `make -C firmware flash` (EK-TM4C1294XL over its ICDI)
#   firmware/udev/61-ek-tm4c1294xl-icdi.rules -> /etc/udev/rules.d/ (ICDI 1cbe:00fd without root)
# Idempotent: returns at once when everything is installed. As root it installs what is
# missing with apt-get (one `apt-get update` first) and copies the udev rule; otherwise it
# names what is missing and exits 1.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PKGS=(gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm libcmocka-dev python3-yaml lm4flash)
RULE_SRC="$ROOT/firmware/udev/61-ek-tm4c1294xl-icdi.rules"
RULE_DST=/etc/udev/rules.d/61-ek-tm4c1294xl-icdi.rules
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
command -v gcc >/dev/null || missing+=(gcc)
command -v make >/dev/null || missing+=(make)
rule_ok() { cmp -s "$RULE_SRC" "$RULE_DST"; }
if [[ ${#missing[@]} -eq 0 ]] && rule_ok; then
  exit 0
fi
if [[ "$(id -u)" -ne 0 ]]; then
  [[ ${#missing[@]} -eq 0 ]] || echo "[setup_firmware] missing Debian packages: ${missing[*]}" >&2
  [[ ${#missing[@]} -eq 0 ]] || echo "[setup_firmware] install them as root: apt-get install -y ${missing[*]}" >&2
  rule_ok || echo "[setup_firmware] udev rule not installed: sudo cp $RULE_SRC $RULE_DST" >&2
  exit 1
fi
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "[setup_firmware] installing: ${missing[*]} (a few minutes, ~3.5 GB)" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  for p in "${PKGS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" \
      || { echo "[setup_firmware] $p did not install" >&2; exit 1; }
  done
fi
if ! rule_ok; then
  install -D -m 0644 "$RULE_SRC" "$RULE_DST"
  # a running udev picks the rule up at once; in a container without udev it applies at the next boot
  command -v udevadm >/dev/null && udevadm control --reload-rules 2>/dev/null || true
  echo "[setup_firmware] udev rule installed: $RULE_DST" >&2
fi
echo "[setup_firmware] done" >&2
