#!/usr/bin/env bash
# Installs the system packages the tests, make prove and the firmware build need (the list below: the ARM
# bare-metal toolchain with newlib, QEMU's ARM system emulator, host compilers, Frama-C, cppcheck, Gappa, Coq and
# Chromium). Idempotent; needs root (or sudo) and Debian's apt.
set -euo pipefail
pkgs=(gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm gcc clang make frama-c-base cppcheck gappa coq libcoq-gappa chromium)
# gcc, clang, make: host builds, firmware; frama-c-base (Eva), cppcheck (MISRA addon), gappa (error bounds), coq + libcoq-gappa (Gappa's certificates): make prove; chromium: the report renders in a browser (tests)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: ${pkgs[*]} already installed"
  exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
  echo "install-deps: no apt-get here; install ${missing[*]} by hand (the tests that need them skip without them)" >&2
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
