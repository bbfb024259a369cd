#!/usr/bin/env bash
# Side-by-side timing of the generated PUMA 560 code and Pinocchio on this
# machine (optional, not in CI; needs PyPI for the `pin` wheel):
#   bash tools/pinocchio_bench/run.sh [RUNS]
# Pinocchio 4.1's C++ algorithms are instantiated from the wheel's headers
# in bench.cpp with g++ -O3 -march=native -DNDEBUG (their best here; the
# wheel's precompiled instantiations are not used); the generated code is
# timed by criterion (`cargo bench --bench regressor`, bench profile) at the
# same state, alternately with Pinocchio in each of RUNS runs (default 3),
# built twice: with the default release settings, and with
# RUSTFLAGS="-C target-cpu=native" (in target/native), the flags
# Pinocchio gets.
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
printf "| run | Pinocchio regressor | generated regressor | ratio | native | ratio | Pinocchio rnea | generated inverse dynamics | ratio | native | ratio |\n|---|---|---|---|---|---|---|---|---|---|---|\n"
filter='^puma560/(regressor|inverse_dynamics)/generated$'
for run in $(seq "$runs"); do
    pin_out=$(target/pinocchio-bench target/puma560.pin.bin)
    cargo bench --bench regressor -- "$filter" > target/pinocchio-bench-rust.log 2>&1
    RUSTFLAGS="-C target-cpu=native" CARGO_TARGET_DIR=target/native \
        cargo bench --bench regressor -- "$filter" > target/pinocchio-bench-native.log 2>&1
    pr=$(awk '/computeJointTorqueRegressor/ {print $4}' <<< "$pin_out")
    pn=$(awk '/pinocchio rnea/ {print $4}' <<< "$pin_out")
    gr=$(criterion_ns "puma560/regressor/generated" target/pinocchio-bench-rust.log)
    gi=$(criterion_ns "puma560/inverse_dynamics/generated" target/pinocchio-bench-rust.log)
    nr=$(criterion_ns "puma560/regressor/generated" target/pinocchio-bench-native.log)
    ni=$(criterion_ns "puma560/inverse_dynamics/generated" target/pinocchio-bench-native.log)
    awk -v r="$run" -v pr="$pr" -v gr="$gr" -v nr="$nr" -v pn="$pn" -v gi="$gi" -v ni="$ni" 'BEGIN {
        printf "| %d | %.0f ns | %.0f ns | %.1f× | %.0f ns | %.1f× | %.0f ns | %.0f ns | %.1f× | %.0f ns | %.1f× |\n",
            r, pr, gr, pr / gr, nr, pr / nr, pn, gi, pn / gi, ni, pn / ni }'
done
