#!/bin/bash
# Run a granheat sweep as a Slurm job array: one array task per shard, each
# running its share of the sweep's runs on the cores it was given.
#
#   sbatch --array=0-15 scripts/slurm_sweep.sbatch validation/mu_series.toml
#
# Resubmitting the same command continues the sweep (--resume): complete runs
# are skipped, killed or timed-out runs continue from their checkpoints.
# After all tasks finish, rebuild the summary over every shard's outputs:
#   build/granheat batch validation/mu_series.toml --summary-only
#
# MPI alternative to the array (granheat built with GRANHEAT_MPI, see the
# README): one job whose ranks take the runs one at a time as they become
# idle, so long and short runs balance; rank 0 writes the summary at the end.
# Replace the #SBATCH lines and the exec line below by, e.g.,
#   #SBATCH --ntasks=32 --cpus-per-task=1 --time=24:00:00 --signal=TERM@120
#   export OMP_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
#   exec mpirun "$GRANHEAT" batch "$SWEEP" --resume   # or: srun --mpi=pmix ...
# (no --jobs, no --shard: one run per rank at a time; resubmit to continue).
# Slurm's SIGTERM reaches the ranks, which stop the batch cleanly.
#SBATCH --job-name=granheat-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=24:00:00
#SBATCH --signal=TERM@120          # SIGTERM 2 min before the limit: runs checkpoint and stop cleanly
#SBATCH --output=granheat-%A_%a.out
#
# The binary: $GRANHEAT if set, else build/granheat of the directory the job
# was submitted from (the repository: under sbatch $0 is Slurm's spooled copy
# of this script, so the script's own location says nothing), else granheat
# on PATH (after cmake --install). A relative SWEEP is relative to that same
# submit directory.
set -euo pipefail
SWEEP="${1:?usage: sbatch --array=0-N scripts/slurm_sweep.sbatch SWEEP.toml}"
SUBMIT_DIR="${SLURM_SUBMIT_DIR:-$PWD}"
cd "$SUBMIT_DIR"
if [[ -z "${GRANHEAT:-}" ]]; then
  if [[ -x "$SUBMIT_DIR/build/granheat" ]]; then
    GRANHEAT="$SUBMIT_DIR/build/granheat"
  elif command -v granheat >/dev/null 2>&1; then
    GRANHEAT="$(command -v granheat)"
  else
    echo "slurm_sweep.sbatch: no granheat binary: tried \$GRANHEAT (unset), $SUBMIT_DIR/build/granheat" \
      "(submit from the repository after building) and granheat on PATH (cmake --install)" >&2
    exit 2
  fi
elif [[ ! -x "$GRANHEAT" ]]; then
  echo "slurm_sweep.sbatch: GRANHEAT='$GRANHEAT' is not an executable file" >&2
  exit 2
fi
[[ -f "$SWEEP" ]] || { echo "slurm_sweep.sbatch: sweep file '$SWEEP' not found (relative to $SUBMIT_DIR)" >&2; exit 2; }
TASKS="${SLURM_ARRAY_TASK_COUNT:-1}"
TASK="${SLURM_ARRAY_TASK_ID:-0}"
# Array ids may not start at 0 (--array=1-16): shard by position in the array.
TASK=$(( TASK - ${SLURM_ARRAY_TASK_MIN:-0} ))
export OMP_NUM_THREADS=1  # one thread per run; --jobs runs side by side
exec "$GRANHEAT" batch "$SWEEP" --shard "$TASK/$TASKS" --jobs "${SLURM_CPUS_PER_TASK:-1}" --resume
