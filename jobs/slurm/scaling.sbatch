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
# The grid's decomposition per element (docs/decomposition.md), PARMCA_SCALING_BLOCKS:
#   empty (default)   strips, [ranks, 1]
#   auto              layout.grid_blocks=[0,0]: the px x pz with the smallest halo per rank count
#   "1x1 2x1 2x2 4x2 4x4"   one PXxPZ per count of PARMCA_SCALING_RANKS (px * pz = ranks)
#
#   sbatch --export=ALL,PARMCA_CASE=lamb-hybrid,PARMCA_SCALING_BLOCKS=auto jobs/slurm/scaling.sbatch
#
# PARMCA_SCALING_BENCH=1 also runs 'parmca bench scaling' (messages, bytes and the time split
# per rank, parmca/bench/scaling.py) on the same ranks and overrides, into the same log.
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
read -r -a shapes <<< "${PARMCA_SCALING_BLOCKS:-}"
blocks=strips
if [ "${#shapes[@]}" -gt 0 ]; then
    if [ "${shapes[*]}" = auto ]; then
        blocks="[0,0]"
    elif [ "${#shapes[@]}" -ne "${#counts[@]}" ]; then
        parmca_log "error: PARMCA_SCALING_BLOCKS='${shapes[*]}' has ${#shapes[@]} shapes for the ${#counts[@]} rank counts '${counts[*]}'; give one PXxPZ per count, or auto"; exit 2
    else
        shape="${shapes[$k]}"
        px="${shape%%x*}"; pz="${shape#*x}"
        if ! [[ "$shape" =~ ^[0-9]+x[0-9]+$ ]] || [ $((px * pz)) -ne "$ranks" ]; then
            parmca_log "error: PARMCA_SCALING_BLOCKS: '$shape' for $ranks ranks; give PXxPZ with px * pz = $ranks"; exit 2
        fi
        blocks="[$px,$pz]"
    fi
    PARMCA_SET="${PARMCA_SET:-} layout.grid_blocks=$blocks"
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
parmca_log "blocks=$blocks" | tee "$dir/$tag.log"
parmca_launch "${launcher[@]}" > >(tee -a "$dir/$tag.log") 2>&1
parmca_report | tee -a "$dir/$tag.log"
rc="$PARMCA_RC"
if [ "${PARMCA_SCALING_BENCH:-0}" = 1 ] && [ "$rc" = 0 ]; then
    bench=("${PARMCA_CMD[0]}" bench scaling)
    [ -n "${PARMCA_CASE:-}" ] && bench+=(--case "$PARMCA_CASE")
    for item in ${PARMCA_SET:-}; do bench+=(--set "$item"); done
    if [ "${PARMCA_DRY_RUN:-0}" = 1 ]; then
        echo "parmca-bench: $(parmca_quote "${launcher[@]}" "${bench[@]}")"
    else
        parmca_log "running: $(parmca_quote "${launcher[@]}" "${bench[@]}")" | tee -a "$dir/$tag.log"
        "${launcher[@]}" "${bench[@]}" 2>&1 | tee -a "$dir/$tag.log"
        rc="${PIPESTATUS[0]}"
    fi
fi
exit "$rc"
