#!/usr/bin/env bash
# parmca developer entry point: set-up, the default run, and the test suite.
#
#   ./dev.sh setup   system packages, .venv, parallel h5py, parmca (idempotent)
#   ./dev.sh run [ARGS]  setup, then `mpirun -n 2 parmca run --out runs/default --force ARGS` and
#                    the figures of that run; ARGS are `parmca run`'s (a case, --set K=V, --restart ...),
#                    e.g. ./dev.sh run lamb-grid --set time.duration=0.3; with --out DIR in ARGS the run
#                    goes there instead, and without --force (an existing run there is kept)
#   ./dev.sh test    setup, then the whole test suite (serial and MPI tests)
#
# Environment knobs:
#   PARMCA_VENV         virtual environment folder          (default: ./.venv)
#   PARMCA_WHEEL_CACHE  where the parallel h5py wheel is kept (default: ~/.cache/parmca/wheels)
#   PARMCA_NP           ranks for `run`                     (default: 2)
#   PARMCA_RUN_DIR      output folder of `run` without --out (default: runs/default)
#   PARMCA_TEST_WORKERS pytest-xdist workers for `test`     (default: auto, one per core; 0: none)
#   PYTHON              interpreter used to make the venv   (default: python3)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
venv="${PARMCA_VENV:-$here/.venv}"
wheels="${PARMCA_WHEEL_CACHE:-$HOME/.cache/parmca/wheels}"
py="${PYTHON:-python3}"

say() { printf '[dev.sh] %s\n' "$*"; }
die() { printf '[dev.sh] error: %s\n' "$*" >&2; exit 1; }

if [ "$(id -u)" = 0 ]; then
    # Open MPI refuses to start as root unless told twice.
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
# One thread per rank: Open MPI binds each rank to a core here.
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}" NUMBA_NUM_THREADS="${NUMBA_NUM_THREADS:-1}"
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"

system_packages() {
    local need=()
    command -v mpicc >/dev/null 2>&1 || need+=(openmpi-bin libopenmpi-dev)
    command -v pkg-config >/dev/null 2>&1 || need+=(pkg-config)
    if ! pkg-config --exists hdf5-openmpi 2>/dev/null; then need+=(libhdf5-openmpi-dev); fi
    [ ${#need[@]} -eq 0 ] && return 0
    command -v apt-get >/dev/null 2>&1 || die "missing ${need[*]} and no apt-get: install Open MPI and HDF5 (openmpi flavour) by hand"
    local sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo"
    say "installing system packages: ${need[*]}"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq openmpi-bin libopenmpi-dev libhdf5-openmpi-dev pkg-config >/dev/null
}

python_env() {
    if [ ! -x "$venv/bin/python" ]; then
        say "creating virtual environment $venv"
        "$py" -m venv "$venv" || die "'$py -m venv' failed: install python3-venv (apt-get install python3-venv)"
    fi
    local pip=("$venv/bin/python" -m pip -q --disable-pip-version-check)
    if ! "$venv/bin/python" -c 'import cython, pkgconfig, numpy, mpi4py, setuptools; assert int(setuptools.__version__.split(".")[0]) >= 77' 2>/dev/null; then
        say "installing build requirements"
        "${pip[@]}" install "setuptools>=77" cython pkgconfig wheel numpy mpi4py
    fi
    if ! "$venv/bin/python" -c 'import h5py, sys; sys.exit(0 if h5py.get_config().mpi else 1)' 2>/dev/null; then
        mkdir -p "$wheels"
        local hdf5ver
        hdf5ver="$(pkg-config --modversion hdf5-openmpi)"
        # The cached wheel is only valid for the HDF5 it was built against.
        local stamp="$wheels/hdf5-openmpi-$hdf5ver"
        if ! ls "$stamp"/h5py-*.whl >/dev/null 2>&1; then
            say "building parallel h5py against HDF5 $hdf5ver (about 4 minutes, once)"
            mkdir -p "$stamp"
            HDF5_MPI=ON CC=mpicc HDF5_PKGCONFIG_NAME=hdf5-openmpi \
                "${pip[@]}" wheel --no-deps --no-binary=h5py --no-build-isolation -w "$stamp" h5py
        fi
        "${pip[@]}" install --force-reinstall --no-deps "$stamp"/h5py-*.whl
        "${pip[@]}" install h5py  # pulls h5py's own requirements (numpy) without replacing it
    fi
    if ! "$venv/bin/python" -c 'import parmca' 2>/dev/null || [ pyproject.toml -nt "$venv/.parmca-installed" ]; then
        say "installing parmca (editable) with its test requirements"
        "${pip[@]}" install -e ".[test]"
        touch "$venv/.parmca-installed"
    fi
}

verify() {
    "$venv/bin/python" - <<'EOF' || die "h5py has no MPI support: remove $wheels and .venv, then run ./dev.sh setup again"
import h5py, sys
sys.exit(0 if h5py.get_config().mpi else 1)
EOF
    timeout 60 mpirun -n 2 --oversubscribe "$venv/bin/python" -c \
        'from mpi4py import MPI; c = MPI.COMM_WORLD; assert c.allreduce(1) == c.size == 2' \
        || die "'mpirun -n 2 python' does not work: check that openmpi-bin is installed and matches libopenmpi-dev (see README, Troubleshooting)"
}

setup() {
    system_packages
    python_env
    verify
    say "environment ready: $venv (activate with 'source $venv/bin/activate')"
}

run_default() {
    setup
    local np="${PARMCA_NP:-2}" out="" prev="" a
    # the figures need the run's folder: the caller's --out if there is one
    for a in "$@"; do
        case "$a" in --out=*) out="${a#--out=}" ;; esac
        [ "$prev" = --out ] && out="$a"
        prev="$a"
    done
    local args=("$@")
    if [ -z "$out" ]; then
        out="${PARMCA_RUN_DIR:-runs/default}"
        args=(--out "$out" --force "$@")
    fi
    say "mpirun -n $np parmca run ${args[*]}"
    mpirun -n "$np" --oversubscribe "$venv/bin/parmca" run "${args[@]}"
    say "drawing figures"
    "$venv/bin/python" postprocess/figures.py "$out/parmca.h5"
}

run_tests() {
    setup
    # pytest-xdist, one worker per core (PARMCA_TEST_WORKERS=N for N, 0 for none), whole
    # test modules per worker so that each module's shared runs are made once, handed out
    # heaviest first (tests/conftest.py, HEAVY_FIRST; tests/README.md); arguments given here
    # come after and win.
    local workers="${PARMCA_TEST_WORKERS:-auto}" xdist=()
    [ "$workers" = 0 ] || xdist=(-n "$workers" --dist loadscope --no-loadscope-reorder)
    "$venv/bin/python" -m pytest "${xdist[@]}" "$@"
}

case "${1:-}" in
    setup) setup ;;
    run) shift; run_default "$@" ;;
    test) shift; run_tests "$@" ;;
    *) echo "usage: ./dev.sh setup | run [parmca run arguments] | test [pytest arguments]" >&2; exit 2 ;;
esac
