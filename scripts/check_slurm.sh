#!/usr/bin/env bash
# scripts/slurm_sweep.sbatch under a real single-node Slurm (Debian slurm-wlm
# and munge): this script writes a slurm.conf for localhost in a temporary
# folder, starts munged, slurmctld and slurmd there (as root), and checks
#
#   (a) `sbatch --array=0-1 scripts/slurm_sweep.sbatch SWEEP.toml`, submitted
#       from the repository without GRANHEAT exported, completes a sweep of
#       4 small runs (2 shards running side by side, both writing the summary);
#   (b) a task cancelled with `scancel --signal=TERM --full` checkpoints its
#       runs (status interrupted, checkpoint file), and the same sbatch
#       command resumes them from their checkpoints to completion;
#   (c) `granheat batch SWEEP.toml --summary-only` then gives the summary.csv
#       a serial `granheat batch` of the same sweep gives in another
#       output_dir: same header, run names, statuses and swept values, and
#       every numeric column equal as printed (the runs are deterministic for
#       their seed and thread count; the summary holds no wall-time column);
#       checked for both sweeps, so (b)'s resumed runs equal uninterrupted ones.
#
# Every daemon is stopped on exit (trap). Exit 0: passed, or skipped (no
# Slurm and not root to install it; the reason is printed); 1: failed.
#
#   scripts/check_slurm.sh                 (.ci/gates slurm runs it)
#
# Environment: BUILD_DIR (default build; its granheat is tested),
# CHECK_SLURM_KEEP=1 keeps the temporary folder (daemon logs, outputs),
# CHECK_SLURM_PORT (default 46817; slurmd uses the next port).
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build}"
GRANHEAT_BIN="$ROOT/$BUILD_DIR/granheat"
PORT="${CHECK_SLURM_PORT:-46817}"
PY=/usr/bin/python3
start_time=$(date +%s)

log() { printf '[check_slurm %3ds] %s\n' "$(($(date +%s) - start_time))" "$*"; }
skip() {
  log "SKIP: $*"
  exit 0
}
fail() {
  log "FAIL: $*"
  exit 1
}

# ------------------------------------------------------------ prerequisites

slurm_tools=(munged mungekey slurmctld slurmd sbatch squeue sinfo scancel)
missing_tool() {
  local t
  for t in "${slurm_tools[@]}"; do
    command -v "$t" >/dev/null 2>&1 || [[ -x "/usr/sbin/$t" ]] || {
      echo "$t"
      return 0
    }
  done
  return 1
}
export PATH="$PATH:/usr/sbin:/sbin"
if tool="$(missing_tool)"; then
  if [[ "$(id -u)" -ne 0 ]]; then
    skip "$tool not found and not root: install Slurm with 'apt-get install slurm-wlm munge' (Debian) to run this check"
  fi
  log "installing slurm-wlm and munge ($tool not found)"
  export DEBIAN_FRONTEND=noninteractive
  { apt-get update -qq && apt-get install -y -qq --no-install-recommends slurm-wlm munge </dev/null; } ||
    fail "apt-get install slurm-wlm munge failed"
  tool="$(missing_tool)" && fail "$tool still missing after installing slurm-wlm and munge"
fi
[[ "$(id -u)" -eq 0 ]] || skip "slurmd must run as root to start jobs; run this check as root"
[[ -x "$GRANHEAT_BIN" ]] || fail "no $BUILD_DIR/granheat: build it first (cmake --build $BUILD_DIR --target granheat)"
"$PY" -c 'import h5py' 2>/dev/null || fail "$PY cannot import h5py (apt-get install python3-h5py)"

# ------------------------------------------------------------ the cluster

T="$(mktemp -d "${TMPDIR:-/tmp}/granheat_slurm.XXXXXX")"
chmod 755 "$T"
pids=()
cleanup() {
  local code=$?
  # Jobs first (slurmd kills their processes), then the daemons.
  if [[ -f "$T/slurm.conf" ]] && ((${#pids[@]} > 0)); then
    SLURM_CONF="$T/slurm.conf" scancel --full --user=root >/dev/null 2>&1 || true
    sleep 1
  fi
  local pid
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -KILL "$pid" 2>/dev/null || true
  done
  if ((code != 0)); then
    local f
    for f in "$T"/slurmctld.log "$T"/slurmd.log "$T"/munged.log "$T"/jobs/*.out; do
      [[ -f "$f" ]] || continue
      printf -- '--- %s (last lines)\n' "${f#"$T"/}"
      tail -15 "$f"
    done
  fi
  if [[ "${CHECK_SLURM_KEEP:-0}" == 1 ]]; then
    log "kept $T"
  else
    rm -rf "$T"
  fi
  exit "$code"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

node="$(hostname -s)"
cpus="$(nproc)"
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/jobs"
chmod 711 "$T/munge"
mungekey --create --keyfile="$T/munge/munge.key" --force 2>/dev/null ||
  dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$T/munge/munge.key"
socket="$T/munge/munge.socket"
# --force: munged refuses to run as root and a socket under a world-writable
# parent (/tmp) without it.
munged --force --key-file="$T/munge/munge.key" --socket="$socket" --pid-file="$T/munge/munged.pid" \
  --log-file="$T/munged.log" --seed-file="$T/munge/munged.seed" ||
  fail "munged did not start (log: munged.log)"
for _ in $(seq 50); do
  [[ -s "$T/munge/munged.pid" ]] && break
  sleep 0.1
done
[[ -s "$T/munge/munged.pid" ]] || fail "munged wrote no pid file"
pids+=("$(cat "$T/munge/munged.pid")")

cat >"$T/slurm.conf" <<EOF
# A one-node cluster on this machine for scripts/check_slurm.sh.
ClusterName=granheat-check
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
SchedulerType=sched/builtin
KillWait=30
MailProg=/bin/true
MessageTimeout=20
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=check Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$T/slurm.conf"

slurmctld -D -i -f "$SLURM_CONF" >"$T/slurmctld.stdout" 2>&1 &
pids+=("$!")
slurmd -D -f "$SLURM_CONF" -N "$node" >"$T/slurmd.stdout" 2>&1 &
pids+=("$!")
log "munged, slurmctld, slurmd started in $T (node $node, $cpus CPUs, port $PORT)"
state=""
for _ in $(seq 120); do
  state="$(sinfo -h -N -n "$node" -o %t 2>/dev/null | head -1)"
  [[ "$state" == idle ]] && break
  for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null || fail "a daemon ended early (pid $pid)"; done
  sleep 0.5
done
[[ "$state" == idle ]] || fail "node $node not idle after 60 s (sinfo: '${state:-no answer}')"
log "sinfo: node $node idle"

# ------------------------------------------------------------ the sweeps

# write_sweep FILE OUTPUT_DIR STRAIN: 4 runs of 200 grains (2 frictions x 2
# kappas), mechanics and heat, one thread each.
write_sweep() {
  cat >"$1" <<EOF
base = "$ROOT/configs/default.toml"
output_dir = "$2"
steady_from_strain = $(awk "BEGIN { print $3 / 2 }")
[set]
"grains.count" = 200
"loading.strain" = $3
"output.every_strain" = 0.02
"output.snapshot_every_strain" = 0.0
"output.checkpoint_every_strain" = 0.05
"preparation.relax_time" = 20.0
"numerics.threads" = 1
[sweep]
"material.friction" = [0.2, 0.5]
"loading.kappa" = [1e-3, 3e-3]
EOF
}

status_of() { # status_of OUT.h5: the output's status attribute
  "$PY" - "$1" <<'EOF' 2>/dev/null || echo unreadable
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    s = f.attrs["status"]
print(s.decode() if isinstance(s, bytes) else s)
EOF
}

outputs_of() { # outputs_of OUTPUT_DIR: the runs' outputs, in order
  find "$1" -maxdepth 1 -name '[0-9][0-9][0-9]_*.h5' ! -name '*.ckpt.h5' 2>/dev/null | sort
}

# submit SWEEP: the README's command from the repository, GRANHEAT unset
# (one CPU per task so that both shards run at once); prints the job id.
submit() {
  (cd "$ROOT" && env -u GRANHEAT sbatch --parsable --array=0-1 --cpus-per-task=1 \
    --output="$T/jobs/%x-%A_%a.out" scripts/slurm_sweep.sbatch "$1") | cut -d';' -f1
}

wait_job_gone() { # wait_job_gone JOBID SECONDS
  local i
  for ((i = 0; i < $2 * 2; ++i)); do
    [[ -z "$(squeue -h -j "$1" 2>/dev/null)" ]] && return 0
    sleep 0.5
  done
  return 1
}

check_all_complete() { # check_all_complete OUTPUT_DIR WHAT
  local o s n=0
  while read -r o; do
    s="$(status_of "$o")"
    [[ "$s" == complete ]] || fail "$2: $(basename "$o") has status '$s', not complete"
    [[ ! -e "${o%.h5}.h5.ckpt.h5" ]] || fail "$2: $(basename "$o") still has a checkpoint"
    n=$((n + 1))
  done < <(outputs_of "$1")
  ((n == 4)) || fail "$2: $n outputs in $1, expected 4"
}

# compare_summaries A.csv B.csv: equal header and rows, numbers as printed.
compare_summaries() {
  "$PY" - "$1" "$2" <<'EOF' || fail "summary $1 differs from the serial batch's $2"
import csv, sys
a, b = (list(csv.reader(open(p))) for p in sys.argv[1:3])
if a[0] != b[0]:
    sys.exit(f"headers differ:\n  {a[0]}\n  {b[0]}")
if len(a) != len(b) or len(a) != 5:
    sys.exit(f"{len(a) - 1} and {len(b) - 1} runs, expected 4 each")
header = a[0]
numeric = [i for i, h in enumerate(header) if h.endswith(("_mean", "_stderr")) or h == "steady_samples"]
if not any(header[i].startswith("k_sum_yy") for i in numeric):
    sys.exit("no k_sum_yy column in " + ",".join(header))
for ra, rb in zip(a[1:], b[1:]):
    if len(ra) != len(header) or len(rb) != len(header):
        sys.exit(f"a row with {len(ra)} / {len(rb)} fields, header has {len(header)}")
    for i, h in enumerate(header):
        if ra[i] != rb[i]:
            sys.exit(f"run {ra[0]}: {h} = {ra[i]!r} (Slurm) vs {rb[i]!r} (serial)")
    if ra[1] != "complete":
        sys.exit(f"run {ra[0]}: status {ra[1]!r}")
print(f"  {len(a) - 1} runs x {len(numeric)} numeric columns equal")
EOF
}

serial_summary() { # serial_summary SWEEP OUTPUT_DIR STRAIN -> OUTPUT_DIR/summary.csv
  write_sweep "$T/serial_$(basename "$1")" "$2" "$3"
  OMP_NUM_THREADS=1 "$GRANHEAT_BIN" batch "$T/serial_$(basename "$1")" >"$T/serial_$(basename "$1" .toml).log" 2>&1 ||
    fail "the serial batch of $(basename "$1") failed (log: serial_$(basename "$1" .toml).log)"
}

# (a) an array sweep completes.
write_sweep "$T/quick.toml" "out_quick" 0.4
job="$(submit "$T/quick.toml")"
[[ "$job" =~ ^[0-9]+$ ]] || fail "sbatch gave no job id ('$job')"
log "(a) submitted job $job: sbatch --array=0-1 scripts/slurm_sweep.sbatch quick.toml (4 runs, 2 shards)"
wait_job_gone "$job" 120 || fail "(a) job $job still queued or running after 120 s"
check_all_complete "$T/out_quick" "(a)"
for task in 0 1; do
  grep -q "summary: " "$T/jobs/granheat-sweep-${job}_$task.out" ||
    fail "(a) shard $task wrote no summary (log: jobs/granheat-sweep-${job}_$task.out)"
done
log "(a) all 4 runs complete, both shards wrote the summary"

# (b) scancel --signal=TERM --full checkpoints, the same sbatch resumes.
write_sweep "$T/long.toml" "out_long" 6.0
job="$(submit "$T/long.toml")"
# Both shards run at once where there are two CPUs (one on a one-CPU node).
running=$((cpus >= 2 ? 2 : 1))
log "(b) submitted job $job (4 longer runs); waiting until $running shards' first runs have checkpointed"
for _ in $(seq 240); do
  n=0
  while read -r o; do [[ -e "$o.ckpt.h5" ]] && n=$((n + 1)); done < <(outputs_of "$T/out_long")
  ((n >= running)) && break
  [[ -z "$(squeue -h -j "$job" 2>/dev/null)" ]] && fail "(b) job $job ended before it could be cancelled"
  sleep 0.25
done
((n >= running)) || fail "(b) $n checkpoints after 60 s, expected $running"
scancel --signal=TERM --full "$job" || fail "(b) scancel --signal=TERM --full $job failed"
wait_job_gone "$job" 60 || fail "(b) job $job did not end within 60 s of its SIGTERM"
interrupted=0
while read -r o; do
  s="$(status_of "$o")"
  case "$s" in
    interrupted)
      [[ -e "$o.ckpt.h5" ]] || fail "(b) $(basename "$o") is interrupted but has no checkpoint"
      interrupted=$((interrupted + 1))
      ;;
    complete) ;;
    *) fail "(b) $(basename "$o") has status '$s' after the SIGTERM (expected interrupted)" ;;
  esac
done < <(outputs_of "$T/out_long")
((interrupted >= running)) || fail "(b) $interrupted runs interrupted with a checkpoint, expected at least $running"
log "(b) after scancel --signal=TERM --full: $interrupted runs interrupted with their checkpoints"
job="$(submit "$T/long.toml")"
log "(b) resubmitted the same command: job $job"
wait_job_gone "$job" 150 || fail "(b) resumed job $job still running after 150 s"
check_all_complete "$T/out_long" "(b)"
cat "$T/jobs/granheat-sweep-${job}"_*.out | grep -q "from its checkpoint" ||
  fail "(b) the resumed job started no run from its checkpoint"
log "(b) resumed from the checkpoints, all 4 runs complete"

# (c) --summary-only equals a serial batch's summary.
for sweep in quick long; do
  strain=0.4
  [[ "$sweep" == long ]] && strain=6.0
  rm -f "$T/out_$sweep/summary.csv"
  "$GRANHEAT_BIN" batch "$T/$sweep.toml" --summary-only >"$T/summary_$sweep.log" 2>&1 ||
    fail "(c) granheat batch $sweep.toml --summary-only failed: $(tail -1 "$T/summary_$sweep.log")"
  serial_summary "$T/$sweep.toml" "serial_$sweep" "$strain"
  log "(c) $sweep: --summary-only vs a serial batch:"
  compare_summaries "$T/out_$sweep/summary.csv" "$T/serial_$sweep/summary.csv"
done

log "PASS (Slurm $(sinfo --version | awk '{print $2}'))"
