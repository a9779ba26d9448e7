#!/usr/bin/env bash
# Node.js and Foxglove's own WebSocket protocol client for the Foxglove tests (the gate of
# scripts/test.sh, like scripts/firmware_toolchain.sh for the firmware): installs Debian's
# `nodejs` and `npm` with apt-get when they are missing and this runs as root, then
# `npm ci` in foxglove/client/ (package.json + package-lock.json: @foxglove/ws-protocol, ws;
# node_modules/ is not in git), again only when the lock file changed since the last install.
#   exit 0  ready: node, npm and foxglove/client/node_modules are there
#   exit 1  missing, and skips are allowed (not CI): the Foxglove client tests will skip, said on stderr
#   exit 3  missing under CI=true (or WBRD_NO_SKIPS=1): CI fails here, naming what is missing
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CLIENT="$ROOT/foxglove/client"
strict=0
[[ "${CI:-}" == "true" || "${WBRD_NO_SKIPS:-}" == "1" ]] && strict=1
missing=()
need=()
command -v node >/dev/null 2>&1 || need+=(nodejs)
command -v npm >/dev/null 2>&1 || need+=(npm)
if [[ ${#need[@]} -gt 0 ]]; then
  if [[ "$(id -u)" == "0" ]] && command -v apt-get >/dev/null 2>&1; then
    echo "[setup_node] apt-get install ${need[*]}" >&2
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"; } >&2 ||
      echo "[setup_node] apt-get install ${need[*]} failed" >&2
  else
    echo "[setup_node] ${need[*]} missing; as root: apt-get install ${need[*]}" >&2
  fi
fi
for c in node npm; do
  command -v "$c" >/dev/null 2>&1 || missing+=("$c")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  stamp="$CLIENT/node_modules/.wbrd-lock"
  if ! cmp -s "$CLIENT/package-lock.json" "$stamp"; then
    echo "[setup_node] npm ci in foxglove/client" >&2
    if (cd "$CLIENT" && npm ci --no-audit --no-fund --loglevel=error) >&2; then
      cp "$CLIENT/package-lock.json" "$stamp"
    else
      missing+=("foxglove/client/node_modules (npm ci failed, see above)")
    fi
  fi
fi
if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi
if [[ $strict -eq 1 ]]; then
  echo "[test] FAIL: CI requires Node.js and Foxglove's client; missing: ${missing[*]}." >&2
  echo "[test] Install them as root with: bash scripts/setup_node.sh" >&2
  exit 3
fi
echo "[test] Node.js or Foxglove's client missing (${missing[*]}): the Foxglove client tests are skipped" >&2
echo "[test] (CI=true or WBRD_NO_SKIPS=1 makes this a failure)" >&2
exit 1
