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
#
# Another offset: sbatch --signal=B:USR1@N, or SBATCH_SIGNAL=B:USR1@N, or PARMCA_SIGNAL_LEAD=N
# with the --signal. Slurm does not tell a job its --signal, so the script takes N from
# PARMCA_SIGNAL_LEAD, else SBATCH_SIGNAL, else from the time left when the signal came (Slurm
# sends it up to a minute early: at most a minute more than asked), and resubmits with
# --signal=B:USR1@N and PARMCA_SIGNAL_LEAD=N. It warns when the time limit is not longer than N.
set -uo pipefail

PARMCA_ROOT="${PARMCA_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}"
# shellcheck source=../common.sh
source "$PARMCA_ROOT/jobs/common.sh"
cd "${SLURM_SUBMIT_DIR:-$PWD}" || exit 2

ranks="${PARMCA_RANKS:-${SLURM_NTASKS:-1}}"
threads="${PARMCA_THREADS:-${SLURM_CPUS_PER_TASK:-1}}"
PARMCA_NRANKS="$ranks"
parmca_setup "$threads" "${SLURM_JOB_ID:-nojob}" || exit 2

# the pre-timeout signal offset, when the job was told it (see the header)
signal_lead="${PARMCA_SIGNAL_LEAD:-}"
if [ -z "$signal_lead" ] && [ -n "${SBATCH_SIGNAL:-}" ]; then
    if [[ "$SBATCH_SIGNAL" =~ @([0-9]+)$ ]]; then signal_lead="${BASH_REMATCH[1]}"; else signal_lead=60; fi
fi
limit="$(squeue -h -j "${SLURM_JOB_ID:-0}" -o %l 2>/dev/null || true)"
limit_s="$(parmca_seconds "$limit" || true)"
end_s="$(date -d "$(squeue -h -j "${SLURM_JOB_ID:-0}" -o %e 2>/dev/null)" +%s 2>/dev/null || true)"
if [ -n "$signal_lead" ]; then
    parmca_check_lead "$limit_s" "$signal_lead" "--signal=B:USR1@$signal_lead"
else
    parmca_check_lead "$limit_s" 300 "this script's --signal=B:USR1@300, unless sbatch was given another"
fi

launcher=(srun --ntasks="$ranks" --cpus-per-task="$threads" --cpu-bind=cores --export=ALL)
parmca_launch "${launcher[@]}"
parmca_report

if [ -z "$signal_lead" ] && [ -n "${PARMCA_SIGNAL_AT:-}" ] && [ -n "$end_s" ]; then
    left=$(( end_s - PARMCA_SIGNAL_AT ))
    # a signal in the last half minute is not the pre-timeout one (scancel, the limit itself)
    if [ "$left" -ge 30 ]; then
        signal_lead="$left"
        parmca_log "the signal came $left s before the time limit: resubmissions get --signal=B:USR1@$left"
    fi
fi

if parmca_wants_resubmit; then
    [ -n "$signal_lead" ] && PARMCA_SIGNAL_LEAD="$signal_lead"
    exports="ALL"
    while IFS= read -r kv; do exports+=",$kv"; done < <(parmca_resubmit_env)
    next=(sbatch --ntasks="$ranks" --cpus-per-task="$threads" --job-name="${SLURM_JOB_NAME:-parmca}")
    [ -n "$limit" ] && next+=(--time="$limit")
    [ -n "$signal_lead" ] && next+=(--signal="B:USR1@$signal_lead")
    [ -n "${SLURM_JOB_NUM_NODES:-}" ] && next+=(--nodes="$SLURM_JOB_NUM_NODES")
    next+=(--export="$exports" "$PARMCA_ROOT/jobs/slurm/parmca.sbatch")
    parmca_log "resubmitting: $(parmca_quote "${next[@]}")"
    "${next[@]}" || { parmca_log "resubmission failed"; exit 1; }
    exit 0
fi
exit "$PARMCA_RC"
