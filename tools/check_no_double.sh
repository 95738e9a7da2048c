#!/usr/bin/env bash
# Fail when a Cortex-M4F library references double-precision helpers: the
# FPv4-SP unit has no double arithmetic, so each such call is a slow software
# routine (and a sign of an unintended float -> double promotion).
#   tools/check_no_double.sh LIB [NM]
set -euo pipefail
lib=$1
nm=${2:-arm-none-eabi-nm}
hits=$("$nm" "$lib" | grep -E '__aeabi_(d[a-z0-9]+|[fiul]+2d|d2[fiul]+[a-z]*)\b|__(extendsfdf2|truncdfsf2)\b' || true)
if [[ -n $hits ]]; then
  echo "FAIL: $lib references double-precision helpers:"
  echo "$hits"
  exit 1
fi
echo "OK: $lib references no double-precision helper"
