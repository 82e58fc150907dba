#!/usr/bin/env bash
# Controller A/B in one binary: the whole step (prepare + feedback) of a given revision (side A)
# and of the working tree (side B), on the same closed-loop states, alternating which goes first
# (benchmarks/ab/). On a shared host whose speed drifts by tens of percent within minutes this
# sees 2-3 % changes that alternate runs of two bench_controller binaries cannot.
#   scripts/ab.sh REV [CONFIG...]    CONFIG: quad1_20 quad2_20 hexa3_20 seed (default: all)
#   PNMPC_AB_STEPS=3000 (steps per configuration), PNMPC_AB_DIR=/tmp/pnmpc-ab (build folder),
#   PNMPC_AB_CPU=0 (run pinned to that CPU; the build is not),
#   PNMPC_AB_B=REV2: side B from that revision instead of the working tree (PNMPC_AB_B=REV gives
#   the harness's own bias: about 1.00, p10-p90 0.9-1.1 per step on the shared host).
# A revision's library headers come from `git archive REV include` and its objects are kept
# (PNMPC_AB_DIR/tree-SHA); both sides use the working tree's loop fixtures
# (benchmarks/control/bench_loop.hpp). Release flags: -O3 -march=native.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
rev=${1:?usage: scripts/ab.sh REV [quad1_20 quad2_20 hexa3_20 seed]}
shift
configs=("$@")
[ ${#configs[@]} -gt 0 ] || configs=(quad1_20 quad2_20 hexa3_20 seed)
dir=${PNMPC_AB_DIR:-/tmp/pnmpc-ab}
mkdir -p "$dir"
# tree REV -> the folder holding that revision's include/ (extracted once)
tree() {
  local sha
  sha=$(git -C "$root" rev-parse --short "$1")
  if [ ! -d "$dir/tree-$sha/include" ]; then
    mkdir -p "$dir/tree-$sha"
    git -C "$root" archive "$sha" include | tar -x -C "$dir/tree-$sha"
  fi
  echo "$dir/tree-$sha"
}
tree_a=$(tree "$rev")
if [ -n "${PNMPC_AB_B:-}" ]; then
  tree_b=$(tree "$PNMPC_AB_B")
  obj_b=$tree_b
else
  tree_b=$root
  obj_b=$dir/work
  mkdir -p "$obj_b"
fi
cxx=${CXX:-g++}
flags=(-std=c++17 -O3 -march=native -DNDEBUG -w -isystem /usr/include/eigen3)
fixtures=(-I"$root/benchmarks" -I"$root/benchmarks/control" -I"$root/tests")
jobs=()
list=""
for c in "${configs[@]}"; do
  case "$c" in quad1_20 | quad2_20 | hexa3_20 | seed) ;; *) echo "ab.sh: unknown configuration '$c'" >&2; exit 2 ;; esac
  list="$list X($c)"
  # A revision's objects are kept; the working tree's are always rebuilt.
  [ -f "$tree_a/a_$c.o" ] ||
    jobs+=("-I$tree_a/include -DPNMPC_AB_NAMESPACE=pnmpc_ab_a -DPNMPC_AB_FACTORY=ab_a_$c -DPNMPC_AB_CONFIG_$c -o $tree_a/a_$c.o")
  [ -n "${PNMPC_AB_B:-}" ] && [ -f "$obj_b/b_$c.o" ] ||
    jobs+=("-I$tree_b/include -DPNMPC_AB_NAMESPACE=pnmpc_ab_b -DPNMPC_AB_FACTORY=ab_b_$c -DPNMPC_AB_CONFIG_$c -o $obj_b/b_$c.o")
done
echo "ab.sh: A = $rev ($tree_a), B = ${PNMPC_AB_B:-the working tree} ($tree_b); compiling ${#jobs[@]} sides (about a minute each)"
if [ ${#jobs[@]} -gt 0 ]; then
  printf '%s\n' "${jobs[@]}" | xargs -P "${PNMPC_JOBS:-$(nproc)}" -I{} sh -c \
    "$cxx ${flags[*]} ${fixtures[*]} {} -c '$root/benchmarks/ab/ab_side.cpp'"
fi
objs=()
for c in "${configs[@]}"; do objs+=("$tree_a/a_$c.o" "$obj_b/b_$c.o"); done
"$cxx" "${flags[@]}" -DPNMPC_AB_CONFIGS="$list" -I"$root/benchmarks/ab" \
  "$root/benchmarks/ab/ab_main.cpp" "${objs[@]}" -lbenchmark -lpthread -o "$dir/ab_main"
# PNMPC_AB_CPU=N pins the run to CPU N (taskset): on a host whose CPUs differ in speed (the
# session 18-21 VM: CPU 1 about 25 % slower) an unpinned run mixes them.
if [ -n "${PNMPC_AB_CPU:-}" ]; then
  taskset -c "$PNMPC_AB_CPU" "$dir/ab_main" "${PNMPC_AB_STEPS:-3000}"
else
  "$dir/ab_main" "${PNMPC_AB_STEPS:-3000}"
fi
