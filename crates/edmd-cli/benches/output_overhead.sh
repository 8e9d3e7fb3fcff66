#!/usr/bin/env bash
# Cost of the outputs: the same run (N = 10^4, one frame per unit of simulated time) with no
# output, with an XYZ trajectory, a GSD trajectory, the thermo log, and all of them. Reports,
# for each, wall-clock seconds and CPU seconds (user + system), each the best of R rounds, and
# the overhead of each against the run without outputs. Trajectories are written on a thread of
# their own, so wall time (what the 10 % budget is about) and CPU time differ: CPU time counts
# the writer thread's work too. The cases alternate within a round, so that a burst of load
# from elsewhere hits all of them alike. The last column is the event loop's own share: the
# summary's `output_seconds` (wall time spent taking frames, handing them to the writer thread,
# writing thermo rows) over the run's `wall_seconds`, the smallest of the R rounds: what the
# outputs cost when the writer thread has a core of its own, whatever else loads the machine.
# Not a test: timings are reported, never asserted.
# WORK=/dev/shm leaves the disk out of it.
#
#   bash crates/edmd-cli/benches/output_overhead.sh [path/to/release/edmd]
#   DIM=2 T=100 WORK=/dev/shm bash crates/edmd-cli/benches/output_overhead.sh  (10^4 discs, φ = 0.3)
#   DIM=1 T=300 WORK=/dev/shm bash crates/edmd-cli/benches/output_overhead.sh  (10^4 beads)
#   R=9 ...  (rounds; default 5)
set -euo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
edmd="${1:-$root/target/release/edmd}"
[ -x "$edmd" ] || { echo "build it first: cargo build --release -p edmd-cli"; exit 1; }
work="$(mktemp -d -p "${WORK:-/tmp}")"; trap 'rm -rf "$work"' EXIT
T="${T:-300}"
R="${R:-5}"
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
cases=("" "--xyz t.xyz --every 1" "--gsd t.gsd --every 1" "--thermo th.csv --every 1"
       "--xyz t.xyz --gsd t.gsd --thermo th.csv --every 1")
names=("no output" "--xyz" "--gsd" "--thermo" "--xyz --gsd --thermo")
# Wall and CPU (user + system) seconds of one run, to the microsecond (/usr/bin/time rounds to
# 10 ms, 4 % of the 1D run).
measure='
import os, subprocess, sys, time
t = time.perf_counter()
p = subprocess.Popen(sys.argv[1:])
_, status, ru = os.wait4(p.pid, 0)
wall = time.perf_counter() - t
if status != 0:
    sys.exit(f"failed: {sys.argv[1:]}")
import json
s = json.load(open("s.json"))
share = s["output_seconds"] / s["wall_seconds"] if s["wall_seconds"] > 0 else 0.0
print(f"{wall:.6f} {ru.ru_utime + ru.ru_stime:.6f} {share:.6f}")'
declare -a wall cpu share
for i in "${!cases[@]}"; do wall[i]=99999; cpu[i]=99999; share[i]=99999; done
for _ in $(seq "$R"); do
  for i in "${!cases[@]}"; do
    # shellcheck disable=SC2086
    read -r e c f < <(cd "$work" && python3 -c "$measure" "$edmd" run n1e4.json -q --no-progress --summary s.json ${cases[i]})
    wall[i]=$(python3 -c "print(min(${wall[i]}, $e))")
    cpu[i]=$(python3 -c "print(min(${cpu[i]}, $c))")
    share[i]=$(python3 -c "print(min(${share[i]}, $f))")
  done
done
collisions=$(cd "$work" && "$edmd" run n1e4.json -q --no-progress --summary s.json && python3 -c "import json; s=json.load(open('$work/s.json')); print(s['pair_collisions']+s['wall_collisions'])")
printf "N = 10^4 (dimension %s), t = 0..%s, %s collisions, one frame per unit time (%s frames), best of %s\n" \
  "${DIM:-1}" "$T" "$collisions" "$((T + 1))" "$R"
printf "%-22s %8s %9s %8s %9s %12s\n" "outputs" "wall s" "overhead" "CPU s" "overhead" "event loop"
for i in "${!cases[@]}"; do
  if [ "$i" = 0 ]; then
    printf "%-22s %8.3f %9s %8.3f %9s %12s\n" "${names[i]}" "${wall[i]}" "-" "${cpu[i]}" "-" "-"
  else
    printf "%-22s %8.3f %8.1f%% %8.3f %8.1f%% %11.1f%%\n" "${names[i]}" "${wall[i]}" \
      "$(python3 -c "print(100*(${wall[i]}-${wall[0]})/${wall[0]})")" "${cpu[i]}" \
      "$(python3 -c "print(100*(${cpu[i]}-${cpu[0]})/${cpu[0]})")" \
      "$(python3 -c "print(100*${share[i]})")"
  fi
done
