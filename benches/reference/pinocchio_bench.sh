#!/usr/bin/env bash
# Times Pinocchio (pip wheel `pin`, header templates compiled here with -O3 -march=native) on our built-in
# G1 (or H1-2), on this machine, for the side-by-side table in docs/benchmarks.md. Not part of the Rust
# build or of CI. Needs python3 with pip and g++; everything goes to ${WORK:-/tmp/hafo-pinocchio}.
#
#   bash benches/reference/pinocchio_bench.sh [g1|h1_2]
#
# then, right after (same machine state): cargo bench --bench dynamics -- --warm-up-time 1 --measurement-time 3
set -euo pipefail
robot="${1:-g1}"
work="${WORK:-/tmp/hafo-pinocchio}"
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$work"
if [ ! -x "$work/venv/bin/python" ]; then
  python3 -m venv "$work/venv"
  "$work/venv/bin/pip" install -q pin==4.1.0
fi
prefix="$("$work/venv/bin/python" -c 'import cmeel, sys; print(cmeel.__path__[0] + ".prefix")' 2>/dev/null ||
  echo "$work/venv/lib/python3.11/site-packages/cmeel.prefix")"
# Eigen's headers are not in the pin wheel; the cmeel-eigen wheel only needs unpacking.
if [ ! -d "$work/eigen/cmeel.prefix/include/eigen3" ]; then
  "$work/venv/bin/pip" download -q --no-deps -d "$work/eigen" cmeel-eigen
  "$work/venv/bin/python" -c "import zipfile, glob; zipfile.ZipFile(glob.glob('$work/eigen/*.whl')[0]).extractall('$work/eigen')"
fi
if [ ! -x "$work/bench" ] || [ "$here/pinocchio_bench.cpp" -nt "$work/bench" ]; then
  g++ -O3 -march=native -DNDEBUG -std=c++17 \
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
    -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
    -I"$prefix/include" -I"$work/eigen/cmeel.prefix/include/eigen3" \
    "$here/pinocchio_bench.cpp" -o "$work/bench"
fi
cargo run --release --quiet --example model_table -- "$robot" > "$work/$robot.txt"
"$work/bench" "$work/$robot.txt"
