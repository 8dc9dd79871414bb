"""Rerun recordings of GTM episodes (needs the ``rerun-sdk`` package, extra ``rerun``).

:class:`RerunRecorder` wraps a single env, :class:`VectorRerunRecorder` a vector env
(:mod:`gtm_gym.rerun.recorder`); the scene they draw (coordinates, airframe, poses, the
default layout) and the ``render_mode="human"`` stream are in :mod:`gtm_gym.rerun.scene`.
The names below are loaded on first use, so importing :mod:`gtm_gym.rerun.scene` does not
load the recorder.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "APPLICATION_ID": "gtm_gym.rerun.scene",
    "blueprint": "gtm_gym.rerun.scene",
    "pose_from_g": "gtm_gym.rerun.scene",
    "RerunRecorder": "gtm_gym.rerun.recorder",
    "VectorRerunRecorder": "gtm_gym.rerun.recorder",
}

__all__ = ["APPLICATION_ID", "RerunRecorder", "VectorRerunRecorder", "blueprint", "pose_from_g"]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'gtm_gym.rerun' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
