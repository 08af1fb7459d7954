#!/usr/bin/env bash
# GPU checks and benchmarks of the sdmp engine on a real adapter, as one script sized to
# finish in about 8 minutes on one H100 (most of it the CPU baseline and the validation).
#
#   benches/gpu_device_run.sh --prepare    # on the development machine: release binaries
#                                        # into .gpu-bin/ (carry it; ~32 MB)
#   benches/gpu_device_run.sh [OUTDIR]     # on the GPU machine, from the repository root
#   benches/gpu_device_run.sh --dry-run [OUTDIR]   # the same on a software adapter
#                                        # (lavapipe), every size / 256, tests skipped:
#                                        # checks the script, measures nothing
#
# On the GPU machine it
#   1. unpacks Vulkan loaders from .gl/*.deb when present (see the device README) and
#      points VK_DRIVER_FILES at NVIDIA's ICD when no other is configured;
#   2. uses .gpu-bin/{sdmp-sweep,suite} when present, else builds them with
#      `cargo build --release` (needs a toolchain and the crates offline);
#   3. refuses a software adapter (llvmpipe/lavapipe): the numbers must come from a GPU;
#   4. runs every GPU test of the suite (`--include-ignored`, CI=true: no adapter fails);
#   5. runs the benches and prints each figure with the adapter's name:
#      - bench --validate on all workloads (GPU vs CPU f32 vs f64; exit 1 on a mismatch),
#      - the GPU throughput at 16 M rollouts x 1000 steps, trusted vs checked shader,
#      - chunks of 16 384 (the old sweep's call size) vs the adapter-sized ones, and
#        2 / 3 / 8 chunks in flight,
#      - the small-batch overhead per call (printed by every GPU bench line),
#      - the headline sweep end to end, GPU vs CPU, and the pipeline cache cold vs warm.
# Logs and JSON go to OUTDIR (default $OUT, else target/gpu-bench).
set -uo pipefail
cd "$(dirname "$0")/.."

if [[ "${1:-}" == "--prepare" ]]; then
    set -e
    cargo build --release --bin sdmp-sweep
    suite=$(cargo test --release --no-run --test suite --message-format=json 2>/dev/null |
        grep -o '"executable":"[^"]*suite-[^"]*"' | tail -1 | cut -d'"' -f4)
    mkdir -p .gpu-bin
    cp target/release/sdmp-sweep .gpu-bin/
    cp "$suite" .gpu-bin/suite
    # the suite's tests find the CLI and the examples through paths fixed at build time
    pwd >.gpu-bin/ROOT
    # ignored by git through its own .gitignore (so it travels only when carried)
    echo '*' >.gpu-bin/.gitignore
    du -sh .gpu-bin
    exit 0
fi

dry=0
if [[ "${1:-}" == "--dry-run" ]]; then dry=1; shift; fi
# rollout counts are divided by this (1 on a GPU)
scale=$((dry ? 256 : 1))
R() { echo $(($1 / scale > 64 ? $1 / scale : 64)); }
out=${1:-${OUT:-target/gpu-bench}}
mkdir -p "$out"
log="$out/gpu_bench.log"
exec > >(tee "$log") 2>&1
t_start=$(date +%s)
step() { echo; echo "=== $* ($(($(date +%s) - t_start)) s)"; }

step "loaders and driver"
if compgen -G ".gl/*.deb" >/dev/null; then
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
fi
nv_icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
if [[ -z "${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-}" && -f $nv_icd ]]; then
    export VK_DRIVER_FILES=$nv_icd
fi
export WGPU_BACKEND=${WGPU_BACKEND:-vulkan}
# a fresh pipeline cache for this run, kept with the results
export SDMP_CACHE_DIR="$out/pipeline-cache"
rm -rf "$SDMP_CACHE_DIR"
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm,memory.total --format=csv 2>/dev/null || true

step "binaries"
if [[ -x .gpu-bin/sdmp-sweep && -x .gpu-bin/suite ]]; then
    mkdir -p target/release
    cp .gpu-bin/sdmp-sweep target/release/sdmp-sweep
    root=$(cat .gpu-bin/ROOT)
    if [[ "$root" != "$PWD" && ! -e "$root" ]]; then
        mkdir -p "$(dirname "$root")" && ln -s "$PWD" "$root"
    fi
    sweep=target/release/sdmp-sweep
    suite=.gpu-bin/suite
else
    cargo build --release --bin sdmp-sweep || exit 1
    suite=$(cargo test --release --no-run --test suite --message-format=json 2>/dev/null |
        grep -o '"executable":"[^"]*suite-[^"]*"' | tail -1 | cut -d'"' -f4)
    sweep=target/release/sdmp-sweep
fi
[[ -x $sweep && -x ${suite:-/nonexistent} ]] || { echo "FAIL: no binaries"; exit 1; }

step "adapter"
probe=$("$sweep" bench --backend gpu --workload ball --rollouts 64 --steps 10 --repeat 1 2>&1)
echo "$probe" | grep -E '^gpu:|call overhead'
adapter=$(echo "$probe" | sed -n 's/^gpu: \([^(]*\) (.*/\1/p' | head -1)
if [[ -z $adapter ]]; then echo "FAIL: no GPU adapter"; echo "$probe"; exit 1; fi
if [[ $dry == 0 ]] && echo "$probe" | grep -q '^gpu: .*(Cpu,'; then
    echo "FAIL: only a software adapter ($adapter); these benchmarks need a GPU"
    exit 1
fi
echo "ADAPTER: $adapter"
status=0

step "GPU tests (every ignored GPU test of the suite, CI=true)"
if [[ $dry == 0 ]]; then
    CI=true "$suite" --include-ignored --test-threads 4 gpu cli_backend hardening::auto \
        || { echo "FAIL: GPU tests"; status=1; }
fi

run() { # label, then the sdmp-sweep arguments
    local label=$1; shift
    echo "--- [$adapter] $label: sdmp-sweep $*"
    "$sweep" "$@" 2>&1 | grep -v '^notice:' || status=1
}

step "validation: GPU vs CPU f32 vs f64 (1 M rollouts x 1000 steps, all workloads)"
run validate bench --backend all --workload all --rollouts $(R 1048576) --steps 1000 \
    --repeat 2 --validate --json "$out/validate.json"

step "throughput: 16 M rollouts x 1000 steps, trusted vs checked shader"
run trusted bench --backend gpu --workload all --rollouts $(R 16777216) --steps 1000 \
    --repeat 3 --json "$out/trusted.json"
run checked bench --backend gpu --workload all --rollouts $(R 16777216) --steps 1000 \
    --repeat 3 --shader-checks --json "$out/checked.json"

step "chunk size and chunks in flight (ball, 4 M rollouts x 1000 steps)"
for c in 16384 65536 262144; do
    run "chunk $c" bench --backend gpu --workload ball --rollouts $(R 4194304) --steps 1000 \
        --repeat 3 --chunk $(R $c)
done
for m in 2 3 8; do
    run "in-flight $m" bench --backend gpu --workload ball --rollouts $(R 4194304) --steps 1000 \
        --repeat 3 --in-flight $m
done

step "small batches: 1024 rollouts x 1 and x 1000 steps"
run "1024 x 1" bench --backend gpu --workload ball --rollouts 1024 --steps 1 --repeat 50
run "1024 x 1000" bench --backend gpu --workload ball --rollouts 1024 --steps 1000 --repeat 20

step "the headline sweep end to end, GPU vs CPU (3 runs each)"
for b in gpu cpu gpu cpu gpu cpu; do
    d=$(mktemp -d)
    s0=$(date +%s.%N)
    "$sweep" --target examples/ball.json --backend $b --out "$d/result.json" >"$d/stdout" 2>&1 || status=1
    s1=$(date +%s.%N)
    echo "[$adapter] sweep --backend $b: $(awk "BEGIN{printf \"%.3f\", $s1 - $s0}") s wall; $(grep -E "^  cover|^total|best style" "$d/stdout" | tr "\n" " " | cut -c1-400)"
done

step "pipeline cache: cold vs warm process (first-use setup)"
rm -rf "$SDMP_CACHE_DIR"
run cold bench --backend gpu --workload all --rollouts 64 --steps 10 --repeat 1
run warm bench --backend gpu --workload all --rollouts 64 --steps 10 --repeat 1

step "done: status $status, $(($(date +%s) - t_start)) s; log $log"
exit $status
