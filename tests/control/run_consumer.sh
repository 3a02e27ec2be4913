#!/usr/bin/env bash
# Installs d2f's controller package from a build tree into a private prefix, then configures, builds
# and runs the out-of-tree C consumer against it: what a robot integrator does with `find_package(d2f)`.
# Usage: run_consumer.sh BUILD_DIR [FLAGS]  — FLAGS (e.g. the sanitizer flags of a sanitizer build)
# go to the consumer's compiler and linker, so it can load a sanitized libd2f_control.
set -euo pipefail
build=$(cd "$1" && pwd)
flags=${2:-}
here=$(cd "$(dirname "$0")" && pwd)
prefix="$build/_control_install"
work="$build/_control_consumer"
rm -rf "$prefix" "$work"
cmake --install "$build" --component control --prefix "$prefix" > /dev/null
cmake -S "$here/consumer" -B "$work" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" > /dev/null
cmake --build "$work" > /dev/null
"$work/consumer" "$work/plan.d2ftraj"
