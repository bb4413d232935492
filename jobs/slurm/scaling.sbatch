#!/bin/bash
#SBATCH --job-name=parmca-scaling
#SBATCH --array=0-4
#SBATCH --ntasks=16
#SBATCH --cpus-per-task=1
#SBATCH --exclusive
#SBATCH --time=01:00:00
#SBATCH --output=scaling-%A_%a.out
# Strong-scaling study as a job array: element k runs the same case on the k-th rank count
# of PARMCA_SCALING_RANKS (default "1 2 4 8 16"; every element allocates --ntasks, the
# largest count, so that the runs see the same nodes), then
#
#   python jobs/scaling_table.py runs/scaling-ARRAYJOBID      # one markdown table
#
#   sbatch --export=ALL,PARMCA_CASE=lamb-grid,PARMCA_SET="time.duration=0.2" jobs/slurm/scaling.sbatch
#   sbatch --array=0-6 --ntasks=64 --export=ALL,PARMCA_SCALING_RANKS="1 2 4 8 16 32 64" jobs/slurm/scaling.sbatch
#
# Each run goes to runs/scaling-ARRAYJOBID/nRANKS/ (PARMCA_SCALING_DIR to change) with its log
# nRANKS.log beside it. No resubmission: a timing run that hits the limit is reported as such.
set -uo pipefail

PARMCA_ROOT="${PARMCA_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}"
# shellcheck source=../common.sh
source "$PARMCA_ROOT/jobs/common.sh"
cd "${SLURM_SUBMIT_DIR:-$PWD}" || exit 2

read -r -a counts <<< "${PARMCA_SCALING_RANKS:-1 2 4 8 16}"
k="${SLURM_ARRAY_TASK_ID:-0}"
if [ "$k" -ge "${#counts[@]}" ]; then
    parmca_log "array index $k has no rank count in PARMCA_SCALING_RANKS='${counts[*]}'"; exit 2
fi
ranks="${counts[$k]}"
if [ "$ranks" -gt "${SLURM_NTASKS:-$ranks}" ]; then
    parmca_log "$ranks ranks do not fit the allocation of ${SLURM_NTASKS} tasks: raise --ntasks"; exit 2
fi
threads="${PARMCA_THREADS:-${SLURM_CPUS_PER_TASK:-1}}"
dir="${PARMCA_SCALING_DIR:-runs/scaling-${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-local}}}"
tag="n$(printf '%03d' "$ranks")"
mkdir -p "$dir"
PARMCA_OUT="$dir/$tag"
PARMCA_FORCE=1
PARMCA_NRANKS="$ranks"
parmca_setup "$threads" "${SLURM_JOB_ID:-nojob}" || exit 2

launcher=(srun --ntasks="$ranks" --cpus-per-task="$threads" --cpu-bind=cores --export=ALL)
parmca_launch "${launcher[@]}" > >(tee "$dir/$tag.log") 2>&1
parmca_report | tee -a "$dir/$tag.log"
exit "$PARMCA_RC"
