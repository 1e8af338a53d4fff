#!/usr/bin/env bash
# Fault injection: tries to break granheat as a careless user or a crashing
# cluster would, and classifies every attempt.
#
#   scripts/fault_injection.sh [--granheat BIN] [--work DIR] [--seed S] [--corruptions N]
#
#   named    the run refused or stopped with exit 2 (or 128+signal where a
#            signal was sent) and a message naming the key, file or dataset
#   correct  the run did what it should (a complete, readable output equal to
#            the reference where there is one)
#   skipped  the fault cannot be made on this machine (e.g. no tmpfs mount)
#   other    anything else: a crash, a hang, a wrong exit code, a silently
#            wrong result, or damage to an output the attempt did not own
#
# Every attempt also checks that a finished run's output (the sentinel) is
# untouched. Exit 0 when no attempt is "other". Defaults: build/granheat, a
# fresh temporary work folder, seed 1, 12 checkpoint corruptions. A few
# minutes on 2 cores. Needs Debian's /usr/bin/python3 with h5py.
set -uo pipefail
# The whole script is one function, parsed before it runs: editing this file
# while it runs cannot change the running copy.
main() {
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/.." && pwd)"
G="$repo/build/granheat" work="" seed=1 corruptions=12
while [[ $# -gt 0 ]]; do
  case "$1" in
    --granheat) G="$(realpath "$2")"; shift ;;
    --work) work="$2"; shift ;;
    --seed) seed="$2"; shift ;;
    --corruptions) corruptions="$2"; shift ;;
    -h|--help) sed -n '2,/^set -uo/p' "${BASH_SOURCE[0]}" | sed '$d'; exit 0 ;;
    *) echo "fault_injection.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
[[ -x "$G" ]] || { echo "fault_injection.sh: no granheat binary at $G (build first or --granheat)" >&2; exit 2; }
PY=/usr/bin/python3
TOOLS="$here/fault_tools.py"
[[ -n "$work" ]] || work="$(mktemp -d -t granheat-faults.XXXXXX)"
mkdir -p "$work" && work="$(realpath "$work")"
CFG="$repo/configs/default.toml"
# Small and quick: 120 grains, a short preparation.
SMALL=(--set grains.count=120 --set preparation.compression_time=300 --set preparation.relax_time=50)

n_named=0 n_correct=0 n_skipped=0 n_other=0
results="$work/results.txt"
: >"$results"

record() { # CASE OUTCOME DETAIL
  local case="$1" outcome="$2" detail="${3:-}"
  case "$outcome" in
    named) n_named=$((n_named + 1)) ;;
    correct) n_correct=$((n_correct + 1)) ;;
    skipped) n_skipped=$((n_skipped + 1)) ;;
    *) outcome=other; n_other=$((n_other + 1)) ;;
  esac
  printf '%-8s %-34s %s\n' "$outcome" "$case" "$detail" | tee -a "$results"
  sentinel_intact "$case"
}

# G ARGS...: run the binary with a timeout; sets RC and ERR (its stderr).
run_g() {
  local errfile="$work/last.err"
  timeout --kill-after=10 "${TIMEOUT:-180}" "$G" "$@" >"$work/last.out" 2>"$errfile"
  RC=$?
  ERR="$(tail -c 2000 "$errfile")"
}

crashed() { grep -qiE 'segmentation|core dumped|terminate called|abort|sanitizer' <<<"$ERR"; }

# expect_named CASE REGEX ARGS...: exit 2 and a message matching REGEX.
expect_named() {
  local case="$1" regex="$2"
  shift 2
  run_g "$@"
  local line
  line="$(grep -v '^\s*$' <<<"$ERR" | tail -n 1)"
  if [[ $RC -eq 2 ]] && ! crashed && grep -qiE "$regex" <<<"$ERR"; then
    record "$case" named "${line:0:110}"
  else
    record "$case" other "rc $RC: ${line:0:100}"
  fi
}

h5status() { "$PY" "$TOOLS" status "$1"; }
h5ok() { "$PY" "$TOOLS" check "$1" >/dev/null 2>&1; }
complete_and_readable() { h5ok "$1" && [[ "$(h5status "$1")" == complete ]]; }

# wait_for COND_CMD... : poll up to 120 s.
wait_for() {
  local k
  for ((k = 0; k < 1200; ++k)); do
    "$@" && return 0
    sleep 0.1
  done
  return 1
}

lock_free() { flock -n "$1" true 2>/dev/null; }

# An interrupted run with a checkpoint: DIR/out.h5 and DIR/out.h5.ckpt.h5.
interrupted_run() { # DIR [extra --set ...]
  local dir="$1"
  shift
  mkdir -p "$dir"
  "$G" run "$CFG" -o "$dir/out.h5" "${SMALL[@]}" --set loading.strain=2 \
    --set output.every_strain=0.02 --set output.snapshot_every_strain=0.5 \
    --set output.checkpoint_every_strain=0.1 "$@" >"$dir/log" 2>&1 &
  local pid=$!
  wait_for test -e "$dir/out.h5.ckpt.h5"
  kill -TERM "$pid" 2>/dev/null
  wait "$pid"
  local rc=$?
  [[ -e "$dir/out.h5.ckpt.h5" && $rc -eq 143 ]]
}

sentinel="$work/sentinel/sentinel.h5"
sentinel_sum=""
sentinel_intact() {
  [[ -n "$sentinel_sum" ]] || return 0
  if [[ "$(sha256sum <"$sentinel")" != "$sentinel_sum" ]]; then
    printf '%-8s %-34s %s\n' other "$1" "damaged the sentinel output" | tee -a "$results"
    n_other=$((n_other + 1))
    sentinel_sum="$(sha256sum <"$sentinel")"
  fi
}

echo "fault injection: $G, work folder $work, seed $seed"
mkdir -p "$work/sentinel"
"$G" run "$CFG" -o "$sentinel" "${SMALL[@]}" --set loading.strain=0.3 >/dev/null 2>&1 ||
  { echo "fault_injection.sh: the sentinel run failed" >&2; exit 2; }
sentinel_sum="$(sha256sum <"$sentinel")"

# --- 1. Concurrent writers -------------------------------------------------
d="$work/concurrent"
mkdir -p "$d"
"$G" run "$CFG" -o "$d/x.h5" "${SMALL[@]}" --set loading.strain=100 >"$d/log" 2>&1 &
first=$!
wait_for test -e "$d/x.h5"
sleep 1
expect_named concurrent.second_run "in use|lock" run "$CFG" -o "$d/x.h5" "${SMALL[@]}"
expect_named concurrent.second_run_overwrite "in use|lock" run "$CFG" -o "$d/x.h5" --overwrite "${SMALL[@]}"
sleep 2
kill -TERM "$first"
wait "$first"
rc=$?
if [[ $rc -eq 143 ]] && h5ok "$d/x.h5" && [[ "$(h5status "$d/x.h5")" == interrupted ]]; then
  record concurrent.first_run_intact correct "rc 143, interrupted, readable"
else
  record concurrent.first_run_intact other "rc $rc, status $(h5status "$d/x.h5")"
fi

# --- 2. Two batches on one sweep; a killed batch with live children -------
d="$work/batch"
mkdir -p "$d"
cat >"$d/sweep.toml" <<EOF
base = "$CFG"
output_dir = "out"
[set]
"grains.count" = 120
"preparation.compression_time" = 300
"preparation.relax_time" = 50
"loading.strain" = 20.0
"output.checkpoint_every_strain" = 0.1
[sweep]
"material.friction" = [0.2, 0.4]
EOF
setsid "$G" batch "$d/sweep.toml" --jobs 2 >"$d/log" 2>&1 &
batch=$!
wait_for test -e "$d/out/000_friction=0.2.h5"
sleep 1
expect_named batch.second_resume "in use|lock|another" batch "$d/sweep.toml" --resume
if ! kill -KILL "$batch" 2>/dev/null; then
  record batch.children_die_with_batch other "the batch ended before it could be killed (make its runs longer)"
fi
wait "$batch" 2>/dev/null
dead=1
for lockfile in "$d"/out/*.h5.lock; do
  wait_for lock_free "$lockfile" || dead=0
done
if [[ $dead -eq 1 ]]; then
  record batch.children_die_with_batch correct "every run's lock released after SIGKILL of the batch"
else
  record batch.children_die_with_batch other "a child still holds its lock"
fi
run_g batch "$d/sweep.toml" --resume
ok=1
for f in "$d"/out/0*.h5; do complete_and_readable "$f" || ok=0; done
if [[ $RC -eq 0 && $ok -eq 1 ]]; then
  record batch.resume_after_kill correct "both runs complete"
else
  record batch.resume_after_kill other "rc $RC"
fi

# --- 3. No silent overwrite ---------------------------------------------
d="$work/overwrite"
mkdir -p "$d"
cp "$sentinel" "$d/done.h5"
sum="$(sha256sum <"$d/done.h5")"
expect_named overwrite.existing_output "exist|overwrite" run "$CFG" -o "$d/done.h5" "${SMALL[@]}"
[[ "$(sha256sum <"$d/done.h5")" == "$sum" ]] || record overwrite.existing_output other "the refused run changed the file"
cp "$CFG" "$d/c.toml"
sum="$(sha256sum <"$d/c.toml")"
expect_named overwrite.output_is_config "config|input" run "$d/c.toml" -o "$d/c.toml" --overwrite "${SMALL[@]}"
[[ "$(sha256sum <"$d/c.toml")" == "$sum" ]] || record overwrite.output_is_config other "the config was changed"
echo "some text" >"$d/notes.txt"
expect_named overwrite.text_file "exist|overwrite" run "$CFG" -o "$d/notes.txt" "${SMALL[@]}"
expect_named overwrite.empty_output_path "usage|-o|output" run "$CFG" -o '' "${SMALL[@]}"

# --- 4. Disk full -------------------------------------------------------
d="$work/full"
mkdir -p "$d"
if [[ $(id -u) -eq 0 ]] && mount -t tmpfs -o size=2m tmpfs "$d" 2>/dev/null; then
  run_g run "$CFG" -o "$d/x.h5" "${SMALL[@]}" --set loading.strain=100 --set output.snapshot_every_strain=0.02
  st="$(h5status "$d/x.h5")"
  if [[ $RC -eq 2 ]] && ! crashed && [[ "$st" == failed* ]]; then
    record disk_full.run named "rc 2, status '${st:0:60}'"
  else
    record disk_full.run other "rc $RC, status '${st:0:60}'"
  fi
  umount "$d"
else
  record disk_full.run skipped "cannot mount a tmpfs here (needs root)"
fi

# --- 5. Corrupted checkpoints at seeded random offsets -------------------
d="$work/corrupt"
if interrupted_run "$d/pristine"; then
  mkdir -p "$d/ref"
  cp "$d/pristine/out.h5" "$d/pristine/out.h5.ckpt.h5" "$d/ref/"
  run_g run --restart "$d/ref/out.h5.ckpt.h5" -o "$d/ref/out.h5"
  if [[ $RC -ne 0 ]]; then
    record corrupt.reference_restart other "the clean restart failed: rc $RC"
  else
    for ((k = 0; k < corruptions; ++k)); do
      t="$d/trial$k"
      mkdir -p "$t"
      cp "$d/pristine/out.h5" "$d/pristine/out.h5.ckpt.h5" "$t/"
      offset="$("$PY" "$TOOLS" corrupt "$t/out.h5.ckpt.h5" "$((seed * 1000 + k))" 8)"
      run_g run --restart "$t/out.h5.ckpt.h5" -o "$t/out.h5"
      line="$(grep -v '^\s*$' <<<"$ERR" | tail -n 1)"
      if [[ $RC -eq 2 ]] && ! crashed && grep -qiE "checkpoint|dataset|corrupt|checksum" <<<"$ERR"; then
        record "corrupt.offset_$offset" named "${line:0:100}"
      elif [[ $RC -eq 0 ]] && "$PY" "$TOOLS" same "$t/out.h5" "$d/ref/out.h5" 2>/dev/null; then
        record "corrupt.offset_$offset" correct "restart equal to the clean restart"
      else
        record "corrupt.offset_$offset" other "rc $RC: ${line:0:90}"
      fi
    done
  fi
  # NaN written into restored arrays.
  for ds in state/particles/position state/particles/velocity state/thermal/theta state/contacts/tangential_displacement; do
    t="$d/nan_${ds//\//_}"
    mkdir -p "$t"
    cp "$d/pristine/out.h5" "$d/pristine/out.h5.ckpt.h5" "$t/"
    "$PY" "$TOOLS" nan "$t/out.h5.ckpt.h5" "$ds"
    expect_named "nan_checkpoint.${ds##*/}" "${ds##*/}" run --restart "$t/out.h5.ckpt.h5" -o "$t/out.h5"
  done
else
  record corrupt.setup other "could not make an interrupted run with a checkpoint"
fi

# --- 6. Restart and resume against other runs' data ---------------------
d="$work/splice"
if interrupted_run "$d/a"; then
  mkdir -p "$d/b"
  "$G" run "$CFG" -o "$d/b/out.h5" "${SMALL[@]}" --set loading.strain=0.3 --set material.friction=0.2 >/dev/null 2>&1
  sum="$(sha256sum <"$d/b/out.h5")"
  expect_named splice.restart_into_other_run "friction|config" run --restart "$d/a/out.h5.ckpt.h5" -o "$d/b/out.h5"
  [[ "$(sha256sum <"$d/b/out.h5")" == "$sum" ]] || record splice.restart_into_other_run other "the other run's output changed"
else
  record splice.setup other "could not make an interrupted run with a checkpoint"
fi
# Resume after editing the sweep: the old outputs are not the new runs.
d="$work/edited"
mkdir -p "$d"
write_sweep() { # FRICTION COUNT
  cat >"$d/sweep.toml" <<EOF
base = "$CFG"
output_dir = "out"
[set]
"grains.count" = $2
"preparation.compression_time" = 300
"preparation.relax_time" = 50
"loading.strain" = 0.3
"material.friction" = $1
[sweep]
"grains.seed" = [1, 2]
EOF
}
write_sweep 0.4 120
"$G" batch "$d/sweep.toml" >/dev/null 2>&1
write_sweep 0.3 120
run_g batch "$d/sweep.toml" --resume
if [[ $RC -eq 0 ]] && "$PY" - "$d/out" <<'EOF'; then
import glob, sys, h5py
files = sorted(glob.glob(sys.argv[1] + "/0*.h5"))
ok = len(files) == 2
for name in files:
    with h5py.File(name, "r") as f:
        config = f.attrs["config"]
        config = config.decode() if isinstance(config, bytes) else config
        ok = ok and "friction = 0.3" in config and f.attrs["status"] in ("complete", b"complete")
sys.exit(0 if ok else 1)
EOF
  record resume.after_editing_set correct "the runs were redone with the new [set]"
else
  record resume.after_editing_set other "rc $RC: the old outputs were kept as the new runs"
fi
# batch --overwrite removes each run's stale checkpoint.
d="$work/stale"
mkdir -p "$d"
cat >"$d/sweep.toml" <<EOF
base = "$CFG"
output_dir = "out"
[set]
"grains.count" = 160
"preparation.compression_time" = 300
"preparation.relax_time" = 50
"loading.strain" = 100
"output.checkpoint_every_strain" = 0.05
[sweep]
"grains.seed" = [1]
EOF
"$G" batch "$d/sweep.toml" >/dev/null 2>&1 &
b=$!
wait_for test -e "$d/out/000_seed=1.h5.ckpt.h5"
kill -TERM "$b"
wait "$b" 2>/dev/null
sed -i 's/"grains.count" = 160/"grains.count" = 120/; s/"loading.strain" = 100/"loading.strain" = 0.3/' "$d/sweep.toml"
"$G" batch "$d/sweep.toml" --overwrite >/dev/null 2>&1
run_g batch "$d/sweep.toml" --resume
count="$("$PY" -c 'import h5py,sys; f=h5py.File(sys.argv[1],"r"); print(len(f["snapshots"][sorted(f["snapshots"])[-1]]["ids"]))' "$d/out/000_seed=1.h5" 2>/dev/null)"
if [[ $RC -eq 0 && ! -e "$d/out/000_seed=1.h5.ckpt.h5" && "$count" == 120 ]]; then
  record resume.after_overwrite_stale_checkpoint correct "120 grains, no stale checkpoint"
else
  record resume.after_overwrite_stale_checkpoint other "rc $RC, grains '$count'"
fi
# --resume verifies a "complete" output instead of trusting its status.
d="$work/trust"
mkdir -p "$d"
write_sweep() {
  cat >"$d/sweep.toml" <<EOF
base = "$CFG"
output_dir = "out"
[set]
"grains.count" = 120
"preparation.compression_time" = 300
"preparation.relax_time" = 50
"loading.strain" = 0.3
[sweep]
"grains.seed" = [1]
EOF
}
write_sweep
"$G" batch "$d/sweep.toml" >/dev/null 2>&1
f="$d/out/000_seed=1.h5"
truncate -s $(($(stat -c %s "$f") * 2 / 3)) "$f"
run_g batch "$d/sweep.toml" --resume
if [[ $RC -eq 0 ]] && complete_and_readable "$f"; then
  record resume.truncated_complete_output correct "re-run, complete and readable"
else
  record resume.truncated_complete_output other "rc $RC, status $(h5status "$f")"
fi
# ... and a "complete" output that lost a snapshot's dataset.
rm -rf "$d/out"
"$G" batch "$d/sweep.toml" >/dev/null 2>&1
"$PY" "$TOOLS" unlink "$f" /snapshots/LAST/positions
run_g batch "$d/sweep.toml" --resume
if [[ $RC -eq 0 ]] && complete_and_readable "$f" &&
  "$PY" -c 'import h5py,sys; f=h5py.File(sys.argv[1],"r"); s=f["snapshots"]; sys.exit(0 if all("positions" in s[k] for k in s) else 1)' "$f"; then
  record resume.complete_output_missing_snapshot_data correct "re-run, every snapshot has its positions"
else
  record resume.complete_output_missing_snapshot_data other "rc $RC: skipped as complete"
fi
# A checkpoint restarted from another working directory.
d="$work/relative"
mkdir -p "$d/run"
(cd "$d/run" && "$G" run "$CFG" -o rel.h5 "${SMALL[@]}" --set loading.strain=2 --set output.checkpoint_every_strain=0.1 >log 2>&1) &
p=$!
wait_for test -e "$d/run/rel.h5.ckpt.h5"
pkill -TERM -f -- "-o rel.h5" 2>/dev/null
wait "$p"
(cd "$work" && run_g run --restart "$d/run/rel.h5.ckpt.h5")
if [[ -e "$d/run/rel.h5" ]] && complete_and_readable "$d/run/rel.h5"; then
  record restart.from_another_directory correct "continued into the run's own output"
else
  record restart.from_another_directory other "status $(h5status "$d/run/rel.h5")"
fi

# --- 7. Overflowing and degenerate configs --------------------------------
for aspect in "[1e300,1e300,1e300]" "[1e120,1e120,1e120]" "[1e-200,1e-200,1e-200]"; do
  expect_named "overflow.check_aspect_$aspect" "cell.aspect" check "$CFG" "${SMALL[@]}" --set "cell.aspect=$aspect"
  expect_named "overflow.run_aspect_$aspect" "cell.aspect" run "$CFG" -o "$work/overflow.h5" --overwrite "${SMALL[@]}" --set "cell.aspect=$aspect"
done
for set in thermal.time_scale=1e-300 material.conductivity=1e300 material.heat_capacity=1e-300 \
  thermal.ambient_coefficient=1e300 material.youngs_modulus=1e-300 thermal.time_scale=1e-20; do
  key="${set%%=*}"
  expect_named "nonfinite.check_$set" "${key//./\\.}" check "$CFG" "${SMALL[@]}" --set "$set"
  expect_named "nonfinite.run_$set" "${key//./\\.}|non-finite|NaN" run "$CFG" -o "$work/nonfinite.h5" --overwrite "${SMALL[@]}" --set "$set"
done

# --- 8. SIGTERM inside a long sub-cycling step -----------------------------
d="$work/sigterm"
mkdir -p "$d"
# About 1e5 explicit sub-steps per step (below the refusal limit).
"$G" run "$CFG" -o "$d/x.h5" "${SMALL[@]}" --set loading.strain=100 --set thermal.time_scale=2e-5 >"$d/log" 2>&1 &
p=$!
wait_for grep -qiE "prepared|shear:|^strain" "$d/log"
sleep 2
kill -TERM "$p"
start=$SECONDS
for ((k = 0; k < 300; ++k)); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$p" 2>/dev/null; then
  kill -KILL "$p"
  wait "$p" 2>/dev/null
  record sigterm.long_subcycling other "still running 30 s after SIGTERM"
else
  wait "$p"
  rc=$?
  if [[ $rc -eq 143 ]] && h5ok "$d/x.h5"; then
    record sigterm.long_subcycling named "stopped in $((SECONDS - start)) s, rc 143, $(h5status "$d/x.h5")"
  else
    record sigterm.long_subcycling other "rc $rc, status $(h5status "$d/x.h5")"
  fi
fi

# --- 9. Command line and sweep files --------------------------------------
expect_named cli.shard_overflow "shard" batch "$work/batch/sweep.toml" --shard 4294967296/4294967297
expect_named cli.jobs_zero "jobs" batch "$work/batch/sweep.toml" --jobs 0
expect_named cli.jobs_huge "jobs" batch "$work/batch/sweep.toml" --jobs 99999
expect_named cli.unknown_flag "usage|--frobnicate" run "$CFG" --frobnicate
expect_named cli.no_subcommand "usage|subcommand"
expect_named cli.restart_with_set "usage|restart" run --restart "$work/x.ckpt.h5" --set grains.count=10
d="$work/sweeps"
mkdir -p "$d"
printf 'base = "."\noutput_dir = "out"\n[sweep]\n"grains.seed" = [1]\n' >"$d/dot.toml"
expect_named sweep.base_is_a_folder "base" batch "$d/dot.toml"
touch "$d/a_file"
printf 'base = "%s"\noutput_dir = "a_file"\n[sweep]\n"grains.seed" = [1]\n' "$CFG" >"$d/dirfile.toml"
expect_named sweep.output_dir_is_a_file "output_dir|a_file" batch "$d/dirfile.toml"

# --- 10. Values that pass check must run --------------------------------
for set in grains.count=2 grains.count=10 grains.count=24 "cell.aspect=[30,1,1]" loading.kappa=1e-12 material.density=1e-30; do
  key="${set%%=*}"
  run_g check "$CFG" "${SMALL[@]}" --set loading.strain=0.2 --set "$set"
  if [[ $RC -eq 2 ]]; then
    if grep -qF "$key" <<<"$ERR" && ! crashed; then
      record "check_then_run.$set" named "check: $(grep -v '^\s*$' <<<"$ERR" | tail -n 1 | cut -c1-90)"
    else
      record "check_then_run.$set" other "check blames another key: $(tail -n 1 <<<"$ERR" | cut -c1-80)"
    fi
    continue
  fi
  run_g run "$CFG" -o "$work/passes.h5" --overwrite "${SMALL[@]}" --set loading.strain=0.2 --set "$set"
  if [[ $RC -eq 0 ]] && complete_and_readable "$work/passes.h5"; then
    record "check_then_run.$set" correct "check passed and the run completed"
  else
    record "check_then_run.$set" other "check passed, run rc $RC: $(tail -n 1 <<<"$ERR" | cut -c1-70)"
  fi
done

total=$((n_named + n_correct + n_skipped + n_other))
echo
echo "fault injection: $total attempts: $n_named named errors, $n_correct correct results, $n_skipped skipped, $n_other other"
echo "results: $results"
[[ $n_other -eq 0 ]]
}
main "$@"
