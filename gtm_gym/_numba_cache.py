"""Keep numba's on-disk cache consistent with the kernel sources.

numba's ``cache=True`` keys a compiled function on its own source file only,
so a kernel that inlines code from another module (the env step inlines the
integrator, which inlines the aero kernel) can be loaded stale after an edit
of that other module. At import we hash the compiled modules together and
drop the package's cache files when the hash changed.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_KERNEL_MODULES = (
    "aero/kernel.py",
    "dynamics/frames.py",
    "dynamics/kernels.py",
    "dynamics/atmosphere.py",
    "envs/core.py",
    "envs/observation.py",
    "envs/reward.py",
    "envs/termination.py",
    "dynamics/parameters.py",
)


def invalidate_stale_caches() -> None:
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for rel in _KERNEL_MODULES:
        try:
            h.update((root / rel).read_bytes())
        except OSError:
            return
    digest = h.hexdigest()
    marker = root / "__pycache__" / "numba_kernels.sha256"
    try:
        if marker.read_text() == digest:
            return
    except OSError:
        pass
    try:
        for pattern in ("*.nbi", "*.nbc"):
            for f in root.rglob(f"__pycache__/{pattern}"):
                f.unlink(missing_ok=True)
        marker.parent.mkdir(exist_ok=True)
        marker.write_text(digest)
    except OSError:
        pass  # read-only install: numba then caches elsewhere or not at all
