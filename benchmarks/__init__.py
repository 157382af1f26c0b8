"""Side-by-side benchmarks (issue 9). ``python -m benchmarks.run`` regenerates docs/performance.md.

BLAS is pinned to one thread unless the caller says otherwise: the problems timed here are
small, and on a 2-core machine (worse, a shared one) OpenBLAS's thread pool costs more in
hand-offs than it saves — the N = 20 closed form took ~30× longer with two threads. The
variables must be set before numpy is first imported, hence here; Dask workers inherit them.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
