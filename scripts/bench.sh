#!/usr/bin/env bash
# Runs every benchmark command the build has and prints their tables. Usage: bench.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
facefit="$build/facefit"
commands=$("$facefit" help | awk '$1 ~ /^bench-/ {print $1}')
if [[ -z "$commands" ]]; then
  echo "bench: no benchmark commands in this build" >&2
  exit 1
fi
echo "# facefit benchmarks ($(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, $(uname -m))"
for command in $commands; do
  echo
  echo "## facefit $command"
  "$facefit" "$command"
done
