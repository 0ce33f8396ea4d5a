"""Numba's first dispatch probes scipy's BLAS; let the probe cost what it needs.

When numba loads its array registries (the first call of any jitted function, cached or
not), `numba/np/arraymath.py` runs `import scipy.linalg.cython_blas` to learn whether
`np.dot` may compile. That import first runs the whole `scipy.linalg` package: 0.22 s
here (array_api_compat cloning numpy, which pulls in numpy.f2py), which is an eighth of a
`dualhoist move`. Our kernel calls no BLAS, and the probe needs the one extension module.

So, when nothing has imported scipy.linalg yet, we load that extension by itself under its
own name (importlib's public loaders; 0.04 s). The probe then finds the real module, and
numba's BLAS stays usable. A later `import scipy.linalg` runs its package as usual; only
the attribute spelling `scipy.linalg.cython_blas` is then unbound, and nothing in scipy
or numba reads it (they import it by name). Any surprise leaves numba to import as it
would have.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import os
import sys

NAME = "scipy.linalg.cython_blas"


def preload_cython_blas() -> bool:
    """Load scipy's cython_blas extension alone if scipy.linalg is not loaded; True if done."""
    if NAME in sys.modules or "scipy.linalg" in sys.modules:
        return False
    try:
        scipy = importlib.util.find_spec("scipy")
        if scipy is None or not scipy.submodule_search_locations:
            return False
        linalg = os.path.join(list(scipy.submodule_search_locations)[0], "linalg")
        finder = importlib.machinery.FileFinder(
            linalg,
            (importlib.machinery.ExtensionFileLoader, importlib.machinery.EXTENSION_SUFFIXES),
        )
        spec = finder.find_spec(NAME)
        if spec is None or spec.loader is None:
            return False
        try:
            module = importlib.util.module_from_spec(spec)
            sys.modules[NAME] = module
            spec.loader.exec_module(module)
        except BaseException:
            sys.modules.pop(NAME, None)
            raise
    except Exception:  # noqa: BLE001 - numba's own import path is the fallback
        return False
    return True
