"""Rerun recordings of GTM episodes (needs the ``rerun-sdk`` package).

:class:`RerunRecorder` wraps a single env, :class:`VectorRerunRecorder` a vector env.
"""

from gtm_gym.rerun.recorder import (
    APPLICATION_ID,
    RerunRecorder,
    VectorRerunRecorder,
    blueprint,
    pose_from_g,
)

__all__ = ["APPLICATION_ID", "RerunRecorder", "VectorRerunRecorder", "blueprint", "pose_from_g"]
