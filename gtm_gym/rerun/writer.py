"""Writing recordings: argument checks, and :class:`Writer`, which encodes and writes
episodes atomically on the caller's thread or on one worker thread."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from gtm_gym._atomic import write_atomic
from gtm_gym.rerun.encode import Episode, encode, templates
from gtm_gym.rerun.scene import APPLICATION_ID, blueprint

#: Values of the recorders' ``blueprint=`` argument.
BLUEPRINT_MODES = ("embed", "directory", None)


# --------------------------------------------------------------------- writing
def check_views(uw: Any, who: str, what: str) -> None:
    """The env must offer the read-only views of :mod:`gtm_gym.envs.views`."""
    for attr in ("flight", "commands", "reward_terms", "episode", "command_names"):
        if not hasattr(uw, attr):
            raise TypeError(f"{who} needs a GTMStallRecovery {what}, got {type(uw)!r}")


def check_full_info(uw: Any, who: str) -> None:
    """The recorders read the per-step info: refuse an env made with ``info="minimal"``."""
    if getattr(uw, "config", {}).get("info", "full") != "full":
        raise ValueError(f"{who} reads the per-step info: make the env with info='full'")


def check_writable(directory: Path, who: str) -> None:
    """Create ``directory`` and probe that a file can be written there (clear error if not)."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".gtm_gym_probe_", dir=directory)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise PermissionError(
            f"{who}: cannot write recordings to {str(directory)!r}: {e.strerror or e}"
        ) from e


class Writer:
    """Encodes and writes episodes, on the caller's thread or on one worker thread."""

    def __init__(self, variant: str, strict: bool, background: bool, blueprint_mode) -> None:
        if blueprint_mode not in BLUEPRINT_MODES:
            raise ValueError(f"blueprint must be one of {BLUEPRINT_MODES}, got {blueprint_mode!r}")
        self.embed_blueprint = blueprint_mode == "embed"
        self.variant = variant
        self.strict = bool(strict)
        self.background = bool(background)
        self._executor = None
        self._pending: list = []
        self.written: list[Path] = []
        templates(variant)  # build the cached blueprint and static chunks now

    def submit(self, ep: Episode, target: Path, reason: str, metrics) -> None:
        if not self.background:
            self._write(ep, target, reason, metrics)
            return
        if self._executor is None:
            from concurrent.futures import ThreadPoolExecutor

            self._executor = ThreadPoolExecutor(1, thread_name_prefix="gtm_gym-rerun")
        self._pending = [f for f in self._pending if not f.done() or f.exception()]
        self._pending.append(self._executor.submit(self._write, ep, target, reason, metrics))

    def _write(self, ep: Episode, target: Path, reason: str, metrics) -> None:
        data = encode(ep, self.variant, reason, metrics, self.strict, self.embed_blueprint)
        # not synced to disk: a recording is cheap to make again, and a sync per episode
        # would cost more than encoding it
        write_atomic(target, data, fsync=False)
        self.written.append(target)

    def write_blueprint(self, target: Path) -> None:
        """The default layout as a ``.rbl`` file (``rerun *.rrd target.rbl`` applies it)."""
        with tempfile.TemporaryDirectory(prefix="gtm_gym_rerun_") as d:
            tmp = os.path.join(d, target.name)  # rerun writes by path: stage it, then copy
            blueprint(self.variant).save(APPLICATION_ID, tmp)
            data = Path(tmp).read_bytes()
        write_atomic(target, data, fsync=False)

    def wait(self) -> None:
        pending, self._pending = self._pending, []
        for fut in pending:
            fut.result()

    def close(self) -> None:
        if self._executor is not None:
            self._executor.shutdown(wait=True)
            self._executor = None
        self.wait()


def episode_set(
    episodes: str | Iterable[int], single_file: bool, path: Path, who: str
) -> set[int] | None:
    """The chosen episode indices (``None``: all), checked against a single-file target."""
    if episodes == "all":
        return None if not single_file else {0}
    if isinstance(episodes, str):
        raise ValueError(f"episodes must be 'all' or a list of indices, got {episodes!r}")
    chosen = {int(i) for i in episodes}
    if single_file and len(chosen) != 1:
        raise ValueError(
            f"{who}: a single file {str(path)!r} records one episode; "
            f"got episodes={sorted(chosen)} (pass a directory instead)"
        )
    return chosen
