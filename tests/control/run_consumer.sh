#!/usr/bin/env bash
# Installs d2f's controller package from a build tree into a private prefix, then configures, builds
# and runs the out-of-tree C consumer against it: what a robot integrator does with `find_package(d2f)`.
set -euo pipefail
build=$(cd "$1" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
prefix="$build/_control_install"
work="$build/_control_consumer"
rm -rf "$prefix" "$work"
cmake --install "$build" --component control --prefix "$prefix" > /dev/null
cmake -S "$here/consumer" -B "$work" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$work" > /dev/null
"$work/consumer" "$work/plan.d2ftraj"
