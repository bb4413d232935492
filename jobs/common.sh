# shellcheck shell=bash
# Shared by jobs/local/run.sh, jobs/slurm/*.sbatch and jobs/pbs/parmca.pbs (sourced, not run).
#
# It builds the ONE parmca command line every launcher runs, sets the environment of the
# ranks, runs the launcher with signal forwarding, and says what the exit code means.
#
# Settings (environment variables):
#   PARMCA_CASE       built-in case name or TOML file          (default: parmca's default case)
#   PARMCA_OUT        output folder                             (default: runs/CASE-JOBID)
#   PARMCA_SET        overrides, space separated: "time.duration=0.3 grid.dx=5"
#   PARMCA_RESTART    checkpoint to continue from; "auto": OUT/checkpoint.h5 if it exists
#   PARMCA_FORCE      1: overwrite an existing output folder (--force)
#   PARMCA_BIN        the parmca executable                    (default: ROOT/.venv/bin/parmca, else parmca)
#   PARMCA_THREADS    numba threads per rank (NUMBA_NUM_THREADS, OMP_NUM_THREADS)
#   PARMCA_MPIIO      romio321 | ompio: exports OMPI_MCA_io (Open MPI's MPI-IO layer; romio321 is the
#                     workaround for collective HDF5 writes that hang on some file systems)
#   PARMCA_NUMBA_CACHE  numba cache folder (default: per user and job under $TMPDIR or /tmp)
#   PARMCA_SIGNAL_LEAD  seconds between the pre-timeout signal and the time limit (Slurm: the
#                     N of --signal=B:USR1@N; PBS: our own alarm); resubmissions keep it
#   PARMCA_DRY_RUN    1: print the environment, launcher and parmca command, run nothing
#
# Exit codes of parmca: 0 finished; 3 stopped early after writing OUT/checkpoint.h5 (pre-timeout
# signal); anything else failed.

PARMCA_ROOT="${PARMCA_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
PARMCA_EXIT_CHECKPOINTED=3

parmca_log() { printf '[parmca-job] %s\n' "$*"; }

# parmca_setup THREADS JOB_ID: environment of the ranks, output folder, the command (PARMCA_CMD).
parmca_setup() {
    local threads="$1" job_id="$2"
    PARMCA_JOB_ID="$job_id"
    export NUMBA_NUM_THREADS="$threads" OMP_NUM_THREADS="$threads" OPENBLAS_NUM_THREADS=1
    # One numba cache per user and job: ranks of many jobs writing one cache can corrupt it.
    export NUMBA_CACHE_DIR="${PARMCA_NUMBA_CACHE:-${TMPDIR:-/tmp}/parmca-numba-${USER:-$(id -un)}-${job_id}}"
    mkdir -p "$NUMBA_CACHE_DIR" 2>/dev/null || true
    case "${PARMCA_MPIIO:-}" in
        "") ;;
        romio321|ompio) export OMPI_MCA_io="$PARMCA_MPIIO" ;;
        *) parmca_log "error: PARMCA_MPIIO must be romio321 or ompio, not '$PARMCA_MPIIO'"; return 2 ;;
    esac
    if [ "$(id -u)" = 0 ]; then
        export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    fi
    parmca_build_command
}

# parmca_build_command: fills the array PARMCA_CMD (and PARMCA_OUT_DIR) from the settings above.
parmca_build_command() {
    local bin="${PARMCA_BIN:-}"
    if [ -z "$bin" ]; then
        if [ -x "$PARMCA_ROOT/.venv/bin/parmca" ]; then bin="$PARMCA_ROOT/.venv/bin/parmca"; else bin=parmca; fi
    fi
    local case_name="${PARMCA_CASE:-}"
    local label
    label="$(basename "${case_name:-default}" .toml)"
    PARMCA_OUT_DIR="${PARMCA_OUT:-runs/${label}-${PARMCA_JOB_ID:-local}}"
    PARMCA_CMD=("$bin" run)
    [ -n "$case_name" ] && PARMCA_CMD+=("$case_name")
    PARMCA_CMD+=(--out "$PARMCA_OUT_DIR")
    local item
    for item in ${PARMCA_SET:-}; do
        PARMCA_CMD+=(--set "$item")
    done
    local restart="${PARMCA_RESTART:-}"
    if [ "$restart" = auto ]; then
        restart=""
        [ -f "$PARMCA_OUT_DIR/checkpoint.h5" ] && restart="$PARMCA_OUT_DIR/checkpoint.h5"
    fi
    [ -n "$restart" ] && PARMCA_CMD+=(--restart "$restart")
    [ "${PARMCA_FORCE:-0}" = 1 ] && PARMCA_CMD+=(--force)
    return 0
}

parmca_quote() { local a out=""; for a in "$@"; do out+="$(printf '%q' "$a") "; done; printf '%s' "${out% }"; }

# parmca_launch LAUNCHER...: runs LAUNCHER... PARMCA_CMD..., forwarding USR1/TERM to it as USR1
# (parmca checkpoints and stops on USR1; srun and Open MPI's mpirun pass USR1 on to the ranks).
# PARMCA_TIMER_S > 0 also sends USR1 that many seconds after the start. Sets PARMCA_RC.
# With PARMCA_DRY_RUN=1 prints the environment, launcher and command instead.
parmca_launch() {
    parmca_log "ranks=${PARMCA_NRANKS:-?} threads=${NUMBA_NUM_THREADS:-?} case=${PARMCA_CASE:-default} out=$PARMCA_OUT_DIR job=${PARMCA_JOB_ID:-}"
    if [ "${PARMCA_DRY_RUN:-0}" = 1 ]; then
        echo "parmca-env: NUMBA_NUM_THREADS=$NUMBA_NUM_THREADS OMP_NUM_THREADS=$OMP_NUM_THREADS NUMBA_CACHE_DIR=$NUMBA_CACHE_DIR OMPI_MCA_io=${OMPI_MCA_io:-}"
        echo "parmca-launcher: $(parmca_quote "$@")"
        echo "parmca-command: $(parmca_quote "${PARMCA_CMD[@]}")"
        PARMCA_RC=0
        return 0
    fi
    parmca_log "running: $(parmca_quote "$@" "${PARMCA_CMD[@]}")"
    "$@" "${PARMCA_CMD[@]}" &
    PARMCA_CHILD=$!
    PARMCA_SIGNALLED=0
    trap 'parmca_forward_signal' USR1 TERM
    local timer=""
    if [ "${PARMCA_TIMER_S:-0}" -gt 0 ] 2>/dev/null; then
        # schedulers without a pre-timeout signal (PBS): our own alarm, PARMCA_TIMER_S from now
        parmca_log "will ask for a checkpoint in ${PARMCA_TIMER_S} s"
        ( trap 'kill "$sleeper" 2>/dev/null; exit 0' TERM
          sleep "$PARMCA_TIMER_S" & sleeper=$!
          wait "$sleeper" && kill -USR1 "$PARMCA_CHILD" 2>/dev/null ) &
        timer=$!
    fi
    local rc
    while :; do
        wait "$PARMCA_CHILD"
        rc=$?
        # wait returns > 128 when a trapped signal interrupted it: keep waiting for the child
        if [ "$rc" -gt 128 ] && kill -0 "$PARMCA_CHILD" 2>/dev/null; then continue; fi
        break
    done
    trap - USR1 TERM
    if [ -n "$timer" ]; then kill "$timer" 2>/dev/null; wait "$timer" 2>/dev/null; fi
    PARMCA_RC=$rc
    return 0
}

parmca_forward_signal() {
    if [ "${PARMCA_SIGNALLED:-0}" = 0 ]; then
        parmca_log "signal received: asking parmca (pid $PARMCA_CHILD) to checkpoint and stop (USR1)"
        PARMCA_SIGNALLED=1
        PARMCA_SIGNAL_AT="$(date +%s)"
        kill -USR1 "$PARMCA_CHILD" 2>/dev/null || true
    fi
}

parmca_wants_resubmit() {
    # true when parmca stopped early after a checkpoint and a resubmission is allowed
    [ "${PARMCA_RC:-1}" = "$PARMCA_EXIT_CHECKPOINTED" ] || return 1
    local count="${PARMCA_RESUBMIT_COUNT:-0}" max="${PARMCA_RESUBMIT_MAX:-20}"
    if [ "$count" -ge "$max" ]; then
        parmca_log "stopped early, but already resubmitted $count times (PARMCA_RESUBMIT_MAX=$max): not again"
        return 1
    fi
    if [ ! -f "$PARMCA_OUT_DIR/checkpoint.h5" ]; then
        parmca_log "exit code 3 but no $PARMCA_OUT_DIR/checkpoint.h5: not resubmitting"
        return 1
    fi
    return 0
}

# parmca_resubmit_env: the variables a resubmitted job needs, as NAME=VALUE words.
parmca_resubmit_env() {
    local out
    out="$(cd "$(dirname "$PARMCA_OUT_DIR")" && pwd)/$(basename "$PARMCA_OUT_DIR")"
    echo "PARMCA_ROOT=$PARMCA_ROOT"
    echo "PARMCA_OUT=$out"
    echo "PARMCA_RESTART=$out/checkpoint.h5"
    echo "PARMCA_RESUBMIT_COUNT=$(( ${PARMCA_RESUBMIT_COUNT:-0} + 1 ))"
    local v
    for v in PARMCA_CASE PARMCA_SET PARMCA_BIN PARMCA_THREADS PARMCA_MPIIO PARMCA_RESUBMIT_MAX PARMCA_NUMBA_CACHE \
             PARMCA_SIGNAL_LEAD; do
        [ -n "${!v:-}" ] && echo "$v=${!v}"
    done
    return 0
}

# parmca_seconds LIMIT: a time limit as Slurm or PBS print it ([D-]HH:MM:SS, MM:SS, or minutes)
# in seconds; nothing (and status 1) for UNLIMITED, INVALID or anything else.
parmca_seconds() {
    local t="$1" d=0 h=0 m=0 s=0
    if [[ "$t" =~ ^([0-9]+)-(.*)$ ]]; then d="${BASH_REMATCH[1]}"; t="${BASH_REMATCH[2]}"; fi
    if [[ "$t" =~ ^([0-9]+):([0-9]+):([0-9]+)$ ]]; then
        h="${BASH_REMATCH[1]}"; m="${BASH_REMATCH[2]}"; s="${BASH_REMATCH[3]}"
    elif [[ "$t" =~ ^([0-9]+):([0-9]+)$ ]]; then
        m="${BASH_REMATCH[1]}"; s="${BASH_REMATCH[2]}"
        [ "$d" != 0 ] && { h="$m"; m="$s"; s=0; }  # D-HH:MM
    elif [[ "$t" =~ ^([0-9]+)$ ]]; then
        if [ "$d" != 0 ]; then h="$t"; else m="$t"; fi  # D-HH, or minutes
    else
        return 1
    fi
    echo $(( ((10#$d * 24 + 10#$h) * 60 + 10#$m) * 60 + 10#$s ))
}

# parmca_check_lead LIMIT_S LEAD_S WHAT: warn when the pre-timeout signal would come at once.
parmca_check_lead() {
    local limit_s="$1" lead="$2" what="$3"
    [ -n "$limit_s" ] && [ -n "$lead" ] || return 0
    if [ "$limit_s" -le "$lead" ]; then
        parmca_log "warning: the time limit (${limit_s} s) is not longer than the pre-timeout signal offset" \
                   "(${lead} s, $what): the signal comes at once, the job only checkpoints and resubmits itself" \
                   "and never finishes; give a longer limit or a smaller offset (sbatch --signal=B:USR1@N, qsub" \
                   "-v PARMCA_SIGNAL_LEAD=N)"
    fi
    return 0
}

# parmca_report: one line on how the run ended; returns the exit code to leave the job with.
parmca_report() {
    case "$PARMCA_RC" in
        0) parmca_log "finished: $PARMCA_OUT_DIR/parmca.h5" ;;
        "$PARMCA_EXIT_CHECKPOINTED")
            parmca_log "stopped early after a checkpoint: continue with PARMCA_RESTART=$PARMCA_OUT_DIR/checkpoint.h5" ;;
        *) parmca_log "parmca failed with exit code $PARMCA_RC" ;;
    esac
    return 0
}
