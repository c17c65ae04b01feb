#!/usr/bin/env bash
# Installs clothmpc into a temporary prefix, builds tests/third_party_plugin against it with
# find_package(clothmpc), runs the installed host with the new plug-in as the plant, and checks
# that a plug-in linking a host library fails to configure.
# Usage: run_test.sh <clothmpc build dir> <source dir>
set -euo pipefail
build="$1"; src="$2"
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$src/tests/third_party_plugin" -B "$work/plugin" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/plugin" -j2 >/dev/null
export CLOTHMPC_PLUGIN_PATH="$work/plugin"
list="$("$work/prefix/bin/clothmpc" plugins)"
echo "$list"
echo "$list" | grep -q "model     model/rigid_sheet" || { echo "FAIL: model/rigid_sheet not listed"; exit 1; }
echo "$list" | grep -q "$work/prefix/lib/clothmpc/plugins/libclothmpc_model_linear_com.so" \
  || { echo "FAIL: the installed host does not find the installed plug-ins"; exit 1; }
cat > "$work/config.json" <<JSON
{"extends": "$src/configs/sim_lin.json",
 "som": {"plugin": "model/rigid_sheet", "n_rows": 4, "n_cols": 4},
 "reference": {"trajectory": "$src/configs/trajectories/traj8.json"}}
JSON
"$work/prefix/bin/clothmpc" run "$work/config.json" --out "$work/run" -q
test -s "$work/run/kpis.json" || { echo "FAIL: no kpis.json"; exit 1; }
grep -q '"som": "model/rigid_sheet"' "$work/run/kpis.json" || { echo "FAIL: plant was not the plug-in"; exit 1; }
echo "third-party plug-in built out of tree and ran: $(grep kpi1_m "$work/run/kpis.json")"
# The conformance suites, installed with the SDK, on the new plug-in alone (docs/plugin-guide.md).
CLOTHMPC_CONFORMANCE_PLUGINS="$(ls "$work"/plugin/libclothmpc_model_rigid_sheet.so)" \
  "$work/prefix/bin/clothmpc_conformance" > "$work/conformance.log" 2>&1 \
  || { tail -40 "$work/conformance.log"; echo "FAIL: model/rigid_sheet fails clothmpc_conformance"; exit 1; }
echo "clothmpc_conformance on model/rigid_sheet: $(grep -E '^\[  PASSED  \]' "$work/conformance.log")"
# The one-way rule is a build error: a plug-in that links a host library fails to configure.
mkdir -p "$work/forbidden"
cat > "$work/forbidden/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.22)
project(forbidden_plugin LANGUAGES CXX)
find_package(clothmpc 0.1 REQUIRED)
clothmpc_add_plugin(model forbidden SOURCES plugin.cc LINK clothmpc::runner)
CMAKE
touch "$work/forbidden/plugin.cc"
if out="$(cmake -S "$work/forbidden" -B "$work/forbidden/build" -DCMAKE_PREFIX_PATH="$work/prefix" 2>&1)"; then
  echo "FAIL: a plug-in linking clothmpc::runner configured"; exit 1
fi
echo "$out" | tr -s ' \n' ' ' | grep -q "plug-in model/forbidden: clothmpc_model_forbidden links clothmpc::runner" \
  || { echo "FAIL: the configure error does not name the plug-in and the target:"; echo "$out"; exit 1; }
echo "a plug-in linking clothmpc::runner fails to configure, as it should"
