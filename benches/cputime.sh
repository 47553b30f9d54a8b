#!/usr/bin/env bash
# CPU time per step of the `stepcost` example, set-up subtracted, best of 3 (perf's task-clock counts only
# while the process runs, so figures survive a machine shared with other work better than wall-clock medians):
#
#   cargo build --release -p nnftsmc-benches --example stepcost
#   benches/cputime.sh [MODE ...]        # modes: controller flight-controller paper rigid-body loop sim3 (default: all)
#
# STEPCOST=path/to/stepcost selects another build (e.g. of an older commit, for a before/after table).
set -euo pipefail
bin=${STEPCOST:-${CARGO_TARGET_DIR:-target}/release/examples/stepcost}
n=${STEPS:-2000000}
cpu_ms() { perf stat -x, -e task-clock "$bin" "$1" "$2" 2>&1 >/dev/null | awk -F, '/task-clock/ {print $1}'; }
best() {
    local b=""
    for _ in 1 2 3; do
        v=$(cpu_ms "$1" "$2")
        b=$(python3 -c "print(min(float('$v'), float('${b:-inf}')))")
    done
    echo "$b"
}
modes=("$@")
[ ${#modes[@]} -eq 0 ] && modes=(controller flight-controller paper rigid-body loop sim3)
for m in "${modes[@]}"; do
    if [ "$m" = sim3 ]; then
        runs=${RUNS:-5}
        c0=$(best "$m" 0)
        c1=$(best "$m" "$runs")
        python3 -c "print('%-10s %7.1f ms CPU per run (%.3f us per step)' % ('$m', ($c1 - $c0) / $runs, ($c1 - $c0) / $runs / 80))"
    else
        c0=$(best "$m" 0)
        c1=$(best "$m" "$n")
        python3 -c "print('%-10s %7.1f ns CPU per step' % ('$m', ($c1 - $c0) * 1e6 / $n))"
    fi
done
