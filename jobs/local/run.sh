#!/usr/bin/env bash
# Run parmca on this machine with mpirun, ranks bound to cores.
#
#   jobs/local/run.sh [-n RANKS] [-t THREADS] [CASE] [SECTION.KEY=VALUE ...]
#   PARMCA_RANKS=4 PARMCA_THREADS=2 PARMCA_MPIIO=romio321 jobs/local/run.sh lamb-grid time.duration=0.3
#
# RANKS (default 2, or PARMCA_RANKS) MPI ranks with THREADS (default 1, or PARMCA_THREADS)
# numba threads each: `mpirun -n RANKS --map-by slot:pe=THREADS --bind-to core`. More
# ranks x threads than cores: --oversubscribe without binding. Other settings: jobs/common.sh
# (PARMCA_OUT, PARMCA_RESTART, PARMCA_FORCE, PARMCA_MPIIO, PARMCA_DRY_RUN, ...).
# PARMCA_AUTO_RESTART=1: if parmca stops early after a checkpoint (exit 3), continue from it.
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=../common.sh
source "$here/../common.sh"

ranks="${PARMCA_RANKS:-2}"
threads="${PARMCA_THREADS:-1}"
while getopts "n:t:h" opt; do
    case "$opt" in
        n) ranks="$OPTARG" ;;
        t) threads="$OPTARG" ;;
        h) sed -n '2,14p' "$0"; exit 0 ;;
        *) sed -n '2,14p' "$0" >&2; exit 2 ;;
    esac
done
shift $((OPTIND - 1))
if [ $# -gt 0 ] && [[ "$1" != *=* ]]; then PARMCA_CASE="$1"; shift; fi
[ $# -gt 0 ] && PARMCA_SET="${PARMCA_SET:-} $*"
PARMCA_NRANKS="$ranks"

parmca_setup "$threads" "local-$(date +%Y%m%d-%H%M%S)-$$" || exit 2

cores="$(nproc 2>/dev/null || echo 1)"
launcher=(mpirun -n "$ranks")
if [ $((ranks * threads)) -le "$cores" ]; then
    launcher+=(--map-by "slot:pe=$threads" --bind-to core)
else
    launcher+=(--oversubscribe --bind-to none)
fi
launcher+=(-x NUMBA_NUM_THREADS -x OMP_NUM_THREADS -x OPENBLAS_NUM_THREADS -x NUMBA_CACHE_DIR)
[ -n "${OMPI_MCA_io:-}" ] && launcher+=(-x OMPI_MCA_io)

while :; do
    parmca_launch "${launcher[@]}"
    parmca_report
    if [ "${PARMCA_AUTO_RESTART:-0}" = 1 ] && parmca_wants_resubmit; then
        PARMCA_RESTART="$PARMCA_OUT_DIR/checkpoint.h5"
        PARMCA_OUT="$PARMCA_OUT_DIR"
        PARMCA_RESUBMIT_COUNT=$(( ${PARMCA_RESUBMIT_COUNT:-0} + 1 ))
        parmca_build_command
        continue
    fi
    break
done
exit "$PARMCA_RC"
