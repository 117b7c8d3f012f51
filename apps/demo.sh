#!/usr/bin/env bash
# The demo behind `./proprio.sh demo`: runs on an already built tree (argument: build folder).
set -euo pipefail
build_dir="$1"; shift || true
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
proprio="$build_dir/apps/proprio"
out="${PROPRIO_DEMO_OUT:-$here/out/demo}"
mkdir -p "$out"

echo "== HyQ model (proprio robot-info) =="
"$proprio" robot-info --robot hyq
