#!/usr/bin/env bash
# Soak test: HOLES hardware-in-the-loop holes in one `arnie play --rig` session against
# `firmware-sim --world --time-scale 4` (SOAK_TIME_SCALE overrides), sampling both processes'
# resident memory (VmRSS from /proc/PID/status) and open file descriptors (/proc/PID/fd) every
# 10 holes. Memory and
# descriptors should stay flat: compare the rows of hole 10 and of the last hole.
#
# Usage:  scripts/soak.sh [HOLES] [WORK_DIR]        (default 500 holes, a new temporary dir)
# Needs:  cargo build --release -p host -p firmware-sim   (TARGET_DIR overrides ./target;
#         SOAK_BIN_DIR names another directory holding both binaries)
# Writes: WORK_DIR/samples.csv  (hole, arnie_rss_kb, arnie_fds, sim_rss_kb, sim_fds, wall_s)
#         WORK_DIR/putts.jsonl  (the session's putt log), WORK_DIR/play.out, WORK_DIR/sim.err
# SOAK_RT=1 runs both processes under the round-robin real-time policy (`chrt -r 1`; root or
# CAP_SYS_NICE): on a machine whose cores are busy with other work (builds), a 4x world gives
# the host only 125 ms of wall time before the controllers' 500 ms watchdog ends their
# sessions, and an ordinary process can be kept off the CPU that long. Both processes sleep
# most of the time (about a quarter of one core between them), so the policy costs the rest
# of the machine little.
# Linux only (/proc). Exit status: arnie's. A hole whose cup was not found or whose ball was
# never seen ends early and the session plays on; a controller fault or a lost controller or
# camera ends the session, and with it the soak: see the end of play.out.
set -euo pipefail

holes=${1:-500}
dir=${2:-$(mktemp -d -t arnie-soak.XXXXXX)}
bin=${SOAK_BIN_DIR:-${TARGET_DIR:-target}/release}
mkdir -p "$dir"
for b in arnie firmware-sim; do
    [[ -x $bin/$b ]] || { echo "soak: $bin/$b missing: cargo build --release -p host -p firmware-sim" >&2; exit 2; }
done

rt=()
if [[ -n ${SOAK_RT:-} ]]; then
    command -v chrt >/dev/null || { echo "soak: SOAK_RT needs chrt (util-linux)" >&2; exit 2; }
    chrt -r 1 true 2>/dev/null || { echo "soak: SOAK_RT: chrt -r 1 was refused (needs root or CAP_SYS_NICE)" >&2; exit 2; }
    rt=(chrt -r 1)
fi

sim_pid=
play_pid=
cleanup() {
    [[ -n $play_pid ]] && kill "$play_pid" 2>/dev/null || true
    [[ -n $sim_pid ]] && kill "$sim_pid" 2>/dev/null || true
}
trap cleanup EXIT

${rt[@]+"${rt[@]}"} "$bin/firmware-sim" --world --time-scale "${SOAK_TIME_SCALE:-4}" --world-seed "${SOAK_WORLD_SEED:-4}" \
    --survey-noise-px 0.1 --cameras "$dir/cameras.sock" --rig-dir "$dir" --ignore-stdin \
    >"$dir/sim.out" 2>"$dir/sim.err" &
sim_pid=$!
for _ in $(seq 100); do [[ -s $dir/sim.out ]] && break; sleep 0.1; done
[[ -s $dir/sim.out ]] || { echo "soak: firmware-sim did not start: $(cat "$dir/sim.err")" >&2; exit 1; }

"$bin/arnie" calibrate cameras --points "$dir/survey.csv" --out "$dir/calibration.toml" >/dev/null

log=$dir/putts.jsonl
rm -f "$log"
start=$(date +%s)
${rt[@]+"${rt[@]}"} "$bin/arnie" play --rig "$dir/rig.toml" --holes "$holes" --log "$log" </dev/null >"$dir/play.out" 2>&1 &
play_pid=$!

rss() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status" 2>/dev/null || echo NA; }
fds() { ls "/proc/$1/fd" 2>/dev/null | wc -l; }
# The hole the session is on: the last hole number in the putt log.
current() { { grep -o '"hole":[0-9]*' "$log" 2>/dev/null || true; } | tail -1 | cut -d: -f2; }

echo "hole,arnie_rss_kb,arnie_fds,sim_rss_kb,sim_fds,wall_s" >"$dir/samples.csv"
next=10
while kill -0 "$play_pid" 2>/dev/null; do
    h=$(current)
    # Sampled once the session has logged the hole's first record: during hole `next`.
    if [[ -n $h ]] && (( h >= next )); then
        echo "$h,$(rss $play_pid),$(fds $play_pid),$(rss $sim_pid),$(fds $sim_pid),$(( $(date +%s) - start ))" \
            | tee -a "$dir/samples.csv"
        if (( next == holes )); then next=$((holes + 1)); else next=$(( next + 10 > holes ? holes : next + 10 )); fi
    fi
    sleep 0.2
done
status=0
wait "$play_pid" || status=$?
play_pid=
echo "soak: arnie exited $status after $(( $(date +%s) - start )) s; last hole $(current) of $holes" >&2
echo "soak: samples in $dir/samples.csv, session output in $dir/play.out" >&2
exit "$status"
