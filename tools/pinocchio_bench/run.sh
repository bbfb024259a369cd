#!/usr/bin/env bash
# Side-by-side timing of the generated PUMA 560 code and Pinocchio on this
# machine (optional, not in CI; needs PyPI for the `pin` wheel):
#   bash tools/pinocchio_bench/run.sh [RUNS]
# Pinocchio 4.1's C++ algorithms are instantiated from the wheel's headers
# in bench.cpp with g++ -O3 -march=native -DNDEBUG (their best here; the
# wheel's precompiled instantiations are not used); the generated code is
# timed by criterion (`cargo bench --bench regressor`, bench profile) at the
# same state, alternately with Pinocchio in each of RUNS runs (default 3),
# built three times: with the default release settings; with
# RUSTFLAGS="-C target-cpu=native" (in target/native), Pinocchio's -march;
# and with FMA contraction as well,
# RUSTFLAGS="-C target-cpu=native -C llvm-args=-fp-contract=fast" (in
# target/native-fma), the like-for-like build: g++ contracts a*b + c into
# FMA by default for C++, -std=c++17 included.
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-3}
venv=target/pinocchio-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q pin cmeel-eigen
prefix=$("$venv/bin/python" -c 'import cmeel, os; print(os.path.join(os.path.dirname(cmeel.__file__), "..", "cmeel.prefix"))')
"$venv/bin/python" -c "import pinocchio as pin; pin.buildModelFromUrdf('models/puma560.urdf').saveToBinary('target/puma560.pin.bin')"
flags=(-std=c++17 -O3 -march=native -DNDEBUG
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12)
if [ ! target/pinocchio-bench -nt tools/pinocchio_bench/bench.cpp ]; then
    g++ "${flags[@]}" -I"$prefix/include" -I"$prefix/include/eigen3" tools/pinocchio_bench/bench.cpp \
        -o target/pinocchio-bench -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lpinocchio_default -lboost_serialization
fi
echo "g++ $(g++ -dumpfullversion) ${flags[*]}; Pinocchio $("$venv/bin/python" -c 'import pinocchio; print(pinocchio.__version__)')"
criterion_ns() {
    # The middle estimate of criterion's "time: [low mid high]" line for $1.
    awk -v id="$1" '$0 ~ id {found=1} found && /time:/ {
        v=$(NF-3); u=$(NF-2); if (u=="µs") v*=1000; if (u=="ms") v*=1e6; print v; exit }' "$2"
}
# The base-reduced module (`puma560_base_reduced`: base parameters, the
# nominally zero ones dropped) computes the same torque of the same fixed
# model as `rnea`, which takes the model's inertias as constants too.
filter='^(puma560/(regressor|inverse_dynamics)/generated|params/puma560/inverse_dynamics/base_reduced)$'
native="-C target-cpu=native"
fma="$native -C llvm-args=-fp-contract=fast"
row() {
    # One table row: run, Pinocchio's time, then each build's time and ratio.
    awk -v r="$1" -v p="$2" -v g="$3" -v n="$4" -v f="$5" 'BEGIN {
        printf "| %d | %.0f ns | %.0f ns | %.1f× | %.0f ns | %.1f× | %.0f ns | %.1f× |", r, p, g, p / g, n, p / n, f, p / f }'
}
times() {
    # $1's time in this run's default, native and native-FMA logs.
    for log in rust native fma; do
        criterion_ns "$1" "target/pinocchio-bench-$log.log"
    done | tr '\n' ' '
}
# Build each of the three benchmark binaries, then replace it (and
# Pinocchio's) by a copy of itself. On this VM a binary just written by
# the linker has run 4× slower than a byte-identical copy of it
# (2026-12-24: the PUMA regressor 506–521 ns against 130–140 ns for six
# fresh copies, the same file every run), which would make every run of
# this script measure the linker's pages.
refresh_bench() {
    local exe
    exe=$(cargo bench --bench regressor --no-run --message-format=json 2>/dev/null |
        sed -n 's/.*"executable":"\([^"]*\)".*/\1/p' | tail -n 1)
    cp "$exe" "$exe.fresh" && mv "$exe.fresh" "$exe"
}
refresh_bench
cp target/pinocchio-bench target/pinocchio-bench.fresh
mv target/pinocchio-bench.fresh target/pinocchio-bench
RUSTFLAGS="$native" CARGO_TARGET_DIR=target/native refresh_bench
RUSTFLAGS="$fma" CARGO_TARGET_DIR=target/native-fma refresh_bench
regressor_rows=()
dynamics_rows=()
base_rows=()
for run in $(seq "$runs"); do
    pin_out=$(target/pinocchio-bench target/puma560.pin.bin)
    cargo bench --bench regressor -- "$filter" > target/pinocchio-bench-rust.log 2>&1
    RUSTFLAGS="$native" CARGO_TARGET_DIR=target/native \
        cargo bench --bench regressor -- "$filter" > target/pinocchio-bench-native.log 2>&1
    RUSTFLAGS="$fma" CARGO_TARGET_DIR=target/native-fma \
        cargo bench --bench regressor -- "$filter" > target/pinocchio-bench-fma.log 2>&1
    pr=$(awk '/computeJointTorqueRegressor/ {print $4}' <<< "$pin_out")
    pn=$(awk '/pinocchio rnea/ {print $4}' <<< "$pin_out")
    regressor_rows+=("$(row "$run" "$pr" $(times "puma560/regressor/generated"))")
    dynamics_rows+=("$(row "$run" "$pn" $(times "puma560/inverse_dynamics/generated"))")
    base_rows+=("$(row "$run" "$pn" $(times "params/puma560/inverse_dynamics/base_reduced"))")
done
header() {
    printf "| run | %s | %s | ratio | native | ratio | native + FMA | ratio |\n|---|---|---|---|---|---|---|---|\n" "$1" "$2"
}
header "Pinocchio computeJointTorqueRegressor" "generated regressor"
printf "%s\n" "${regressor_rows[@]}"
echo
header "Pinocchio rnea" "generated inverse_dynamics (θ: 60)"
printf "%s\n" "${dynamics_rows[@]}"
echo
header "Pinocchio rnea" "base-reduced inverse_dynamics (θ_b: 20)"
printf "%s\n" "${base_rows[@]}"
