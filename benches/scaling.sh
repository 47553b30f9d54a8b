#!/usr/bin/env bash
# Two-core scaling of the batch runner against the machine's own: in each repetition, in turn,
#   - one process flying N sim-3 runs alone, then two such processes at once (no shared memory, no thread
#     pool: the ceiling for any parallel runner on this machine);
#   - `batch::run_parallel` over 2N runs on 1 thread, then on 2 threads;
# and the median over the repetitions of each speed-up (2 t_alone / t_both, t_1 / t_2).
#
#   cargo build --release -p nnftsmc-benches --example stepcost
#   benches/scaling.sh [N] [REPETITIONS]      # defaults 8 and 9
set -euo pipefail
bin=${STEPCOST:-${CARGO_TARGET_DIR:-target}/release/examples/stepcost}
runs=${1:-8}
reps=${2:-9}
now() { date +%s.%N; }
procs=()
batch=()
for _ in $(seq "$reps"); do
    t0=$(now)
    "$bin" sim3 "$runs"
    t1=$(now)
    "$bin" sim3 "$runs" &
    "$bin" sim3 "$runs" &
    wait
    t2=$(now)
    "$bin" batch $((2 * runs)) 1
    t3=$(now)
    "$bin" batch $((2 * runs)) 2
    t4=$(now)
    p=$(python3 -c "print(f'{2 * ($t1 - $t0) / ($t2 - $t1):.3f}')")
    b=$(python3 -c "print(f'{($t3 - $t2) / ($t4 - $t3):.3f}')")
    procs+=("$p")
    batch+=("$b")
    python3 -c "print(f'processes: alone {$t1 - $t0:.3f} s, two at once {$t2 - $t1:.3f} s, {$p}x;  batch: 1 thread {$t3 - $t2:.3f} s, 2 threads {$t4 - $t3:.3f} s, {$b}x')"
done
p=$(IFS=,; echo "${procs[*]}")
b=$(IFS=,; echo "${batch[*]}")
python3 -c "import statistics as s; print(f'median over {$reps} repetitions: two processes {s.median([$p]):.2f}x, batch runner on 2 threads {s.median([$b]):.2f}x ({$runs} and {2 * $runs} sim-3 runs)')"
