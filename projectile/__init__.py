"""projectile: a standalone 3-D SPH solver (numba) for soft bird substitutes.

Units: SI throughout (m, kg, s, Pa, N, J). Knows nothing of finite elements; a target enters only
as external accelerations that the caller adds (see ``coupling/``).
"""
import os

# OpenMP workers sleep between parallel regions instead of spinning (unless the user set the
# policy): with libgomp's spinning default, a 2-thread run beside one busy process stepped about
# 6x slower than on one thread (docs/performance.md, "A shared machine").
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
