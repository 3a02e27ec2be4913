#!/usr/bin/env bash
# Examples are tests (docs/style.rst 15): run every Python example and every built C++ example; any
# non-zero exit fails `make test`.
set -euo pipefail
py=${1:-.venv/bin/python}
build=${2:-build}
n=0
for ex in examples/*.py; do
  [ -e "$ex" ] || continue
  echo "example: $ex"
  "$py" "$ex" > /dev/null
  n=$((n + 1))
done
if [ -d "$build/examples" ]; then
  for ex in "$build"/examples/example_*; do
    [ -x "$ex" ] || continue
    echo "example: $ex"
    "$ex" > /dev/null
    n=$((n + 1))
  done
fi
echo "examples: $n passed, 0 failed"
