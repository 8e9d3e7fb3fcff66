#!/usr/bin/env bash
# Cost of the outputs: the same run (N = 10^4, one frame per unit of simulated time) with no
# output, with an XYZ trajectory, a GSD trajectory, the thermo log, and all of them. Prints CPU
# seconds (user + system, best of 5: steadier than wall time on a shared machine) and the
# overhead against the run without outputs. Not a test: timings are reported, never asserted.
# WORK=/dev/shm/x leaves the disk out of it.
#
#   bash crates/edmd-cli/benches/output_overhead.sh [path/to/release/edmd]
#   DIM=2 T=30 bash crates/edmd-cli/benches/output_overhead.sh   (10^4 discs, φ = 0.3)
set -euo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
edmd="${1:-$root/target/release/edmd}"
[ -x "$edmd" ] || { echo "build it first: cargo build --release -p edmd-cli"; exit 1; }
work="$(mktemp -d -p "${WORK:-/tmp}")"; trap 'rm -rf "$work"' EXIT
T="${T:-300}"
if [ "${DIM:-1}" = 2 ]; then
  # DIM=2: 10^4 discs at area fraction 0.3 in a periodic box.
  cat > "$work/n1e4.json" <<JSON
{"dimension": 2, "box": {"x": "periodic", "y": "periodic"}, "radius": 0.5,
 "generate": {"count": 10000, "area_fraction": 0.3, "positions": "hexagonal",
              "velocities": {"maxwell": {"temperature": 1.0}}},
 "seed": 1, "stop": {"time": $T}}
JSON
else
  cat > "$work/n1e4.json" <<JSON
{"dimension": 1, "box": {"length": 20000.0}, "radius": 0.5,
 "generate": {"count": 10000, "positions": "random",
              "velocities": {"maxwell": {"temperature": 1.0}}},
 "seed": 1, "stop": {"time": $T}}
JSON
fi
best() {  # best CPU time of 5 runs of: edmd run n1e4.json "$@"
  local b=99
  for _ in 1 2 3 4 5; do
    local t
    t=$( { cd "$work" && /usr/bin/time -f "%U %S" "$edmd" run n1e4.json -q --no-progress "$@"; } 2>&1 | tail -1 | awk '{print $1 + $2}')
    b=$(python3 -c "print(min($b, $t))")
  done
  echo "$b"
}
base=$(best)
collisions=$(cd "$work" && "$edmd" run n1e4.json -q --no-progress --summary s.json && python3 -c "import json; s=json.load(open('$work/s.json')); print(s['pair_collisions']+s['wall_collisions'])")
printf "N = 10^4 (dimension ${DIM:-1}), t = 0..%s, %s collisions, one frame per unit time (%s frames)\n" "$T" "$collisions" "$((T + 1))"
printf "%-28s %8.3f s\n" "no output" "$base"
for case in "--xyz t.xyz --every 1" "--gsd t.gsd --every 1" "--thermo th.csv --every 1" \
            "--xyz t.xyz --gsd t.gsd --thermo th.csv --every 1"; do
  # shellcheck disable=SC2086
  t=$(best $case)
  printf "%-28s %8.3f s  overhead %5.1f %%\n" "${case%% --every 1}" "$t" \
    "$(python3 -c "print(100*($t-$base)/$base)")"
done
