"""Rerun recordings of GTM episodes: :class:`RerunRecorder` (needs the ``rerun-sdk`` package)."""

from gtm_gym.rerun.recorder import APPLICATION_ID, RerunRecorder, blueprint, pose_from_g

__all__ = ["APPLICATION_ID", "RerunRecorder", "blueprint", "pose_from_g"]
