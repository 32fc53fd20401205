#!/usr/bin/env bash
# Install PySPH 1.0b2 into its own virtual environment (it is not a molstress dependency), for
# benchmarks/bench_pysph.py:
#
#     bash benchmarks/install_pysph.sh [VENV_DIR]     # default: ./pysph-venv
#
# PySPH 1.0b2 (2025) builds only against Cython < 3 and numpy < 2, and its GPU neighbour cache
# reads ndarray.data, which numpy's C API hides from code built with NPY_NO_DEPRECATED_API; the
# three affected lines are rewritten to np.PyArray_DATA before building. Serial and OpenMP
# builds need a C/C++ compiler with OpenMP (gcc). About 2 minutes on 2 cores.
set -euo pipefail
VENV=${1:-pysph-venv}
PYTHON=${PYTHON:-python3}
$PYTHON -m venv "$VENV"
PIP="$VENV/bin/pip"
$PIP install --quiet --upgrade pip
$PIP install --quiet "numpy<2" "cython<3" mako pytools beaker setuptools wheel
$PIP install --quiet --no-build-isolation compyle cyarray
SRC=$(mktemp -d)
$PIP download --quiet --no-deps --no-build-isolation "pysph==1.0b2" -d "$SRC"
tar -xzf "$SRC"/pysph-1.0b2.tar.gz -C "$SRC"
sed -i 's/<unsigned int\*> self\._\([a-z_]*\)\.data/<unsigned int*> np.PyArray_DATA(self._\1)/' \
    "$SRC"/pysph-1.0b2/pysph/base/gpu_nnps_base.pyx
rm -f "$SRC"/pysph-1.0b2/pysph/base/gpu_nnps_base.cpp
$PIP install --quiet --no-build-isolation "$SRC"/pysph-1.0b2
rm -rf "$SRC"
echo "PySPH installed: $VENV/bin/pysph"
