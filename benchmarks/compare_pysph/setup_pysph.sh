#!/usr/bin/env bash
# Create PySPH 1.0b2's own venv (benchmarks/compare_pysph/.venv-pysph, gitignored).
# numpy < 2: the shipped solid_mech/rings.py formats a 1-element array with %g and fails on numpy 2.
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
VENV="$HERE/.venv-pysph"
PY="${PYSPH_PYTHON:-python3}"
if [ -x "$VENV/bin/python" ] && "$VENV/bin/python" -c "import pysph" 2>/dev/null; then
    echo "pysph venv ready: $VENV"; exit 0
fi
"$PY" -m venv "$VENV"
"$VENV/bin/pip" install -q -U pip
"$VENV/bin/pip" install -q "numpy<2" "cython<3.1" mako setuptools wheel
"$VENV/bin/pip" install -q cyarray compyle pytools
"$VENV/bin/pip" install -q --no-build-isolation "pysph==1.0b2"
"$VENV/bin/python" -c "import pysph, numpy; print('pysph', pysph.__version__, 'numpy', numpy.__version__)"
