#!/bin/bash
#SBATCH --job-name=parmca
#SBATCH --ntasks=4
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --signal=B:USR1@300
#SBATCH --output=parmca-%j.out
#SBATCH --open-mode=append
# One parmca run under Slurm, resubmitting itself from the last checkpoint when the time
# limit stops it early.
#
#   sbatch --ntasks=16 --cpus-per-task=2 --time=12:00:00 \
#          --export=ALL,PARMCA_CASE=lamb-hybrid,PARMCA_SET="time.duration=2.0" jobs/slurm/parmca.sbatch
#
# Submit from the repository root (or set PARMCA_ROOT): Slurm runs a copy of this script.
# Ranks = --ntasks, numba threads per rank = --cpus-per-task (srun binds each rank to its
# cores). 300 s before the limit Slurm sends USR1 to this script (--signal=B:USR1@300),
# which passes it to srun and on to the ranks: parmca writes OUT/checkpoint.h5 and exits
# with code 3, and this script submits the same job again with PARMCA_RESTART pointing at
# the checkpoint (at most PARMCA_RESUBMIT_MAX times, default 20). Settings: jobs/common.sh.
set -uo pipefail

PARMCA_ROOT="${PARMCA_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}"
# shellcheck source=../common.sh
source "$PARMCA_ROOT/jobs/common.sh"
cd "${SLURM_SUBMIT_DIR:-$PWD}" || exit 2

ranks="${PARMCA_RANKS:-${SLURM_NTASKS:-1}}"
threads="${PARMCA_THREADS:-${SLURM_CPUS_PER_TASK:-1}}"
PARMCA_NRANKS="$ranks"
parmca_setup "$threads" "${SLURM_JOB_ID:-nojob}" || exit 2

launcher=(srun --ntasks="$ranks" --cpus-per-task="$threads" --cpu-bind=cores --export=ALL)
parmca_launch "${launcher[@]}"
parmca_report

if parmca_wants_resubmit; then
    exports="ALL"
    while IFS= read -r kv; do exports+=",$kv"; done < <(parmca_resubmit_env)
    limit="$(squeue -h -j "${SLURM_JOB_ID:-0}" -o %l 2>/dev/null || true)"
    next=(sbatch --ntasks="$ranks" --cpus-per-task="$threads" --job-name="${SLURM_JOB_NAME:-parmca}")
    [ -n "$limit" ] && next+=(--time="$limit")
    [ -n "${SLURM_JOB_NUM_NODES:-}" ] && next+=(--nodes="$SLURM_JOB_NUM_NODES")
    next+=(--export="$exports" "$PARMCA_ROOT/jobs/slurm/parmca.sbatch")
    parmca_log "resubmitting: $(parmca_quote "${next[@]}")"
    "${next[@]}" || { parmca_log "resubmission failed"; exit 1; }
    exit 0
fi
exit "$PARMCA_RC"
