"""Record episodes of the GTM environments to rerun ``.rrd`` files.

Coordinates, airframe, poses and the default layout: :mod:`gtm_gym.rerun.scene`; the
encoding of an episode: :mod:`gtm_gym.rerun.encode`; writing: :mod:`gtm_gym.rerun.writer`.

Entities written per episode (``sim_time`` duration timeline, seconds):

* ``/world`` view coordinates; ``/world/ground`` the ground plane at altitude 0 (static);
  ``/world/path`` the flight path (static line strip); ``/world/aircraft`` pose per row,
  ``/world/aircraft/body`` the airframe at true scale (span 2.09 m, length 1.95 m; boxes,
  static); ``/world/velocity`` the velocity vector (arrow of 0.1 s of flight) per row.
* ``/plots/...`` :class:`rerun.Scalars`, one row per entry of the trajectory: see
  :data:`FLIGHT_SERIES` (from ``info["flight"]``, angles in degrees; rows at the reset and
  after every step) and ``/plots/surfaces``, ``/plots/thrust``, ``/plots/reward_terms``,
  ``/plots/reward`` (one row per step: commanded surfaces and thrust are the env's commands
  after its action mapping, actual ones from ``info["flight"]``).
* ``/episode/scenario``, ``/episode/termination``, ``/episode/metrics``: text documents.

:class:`RerunRecorder` wraps a single env; :class:`VectorRerunRecorder` records chosen
sub-envs of the vector env (the same files; env ``i`` of a vector env reset with seed ``s``
gives the recording of a single env reset with seed ``s + i``).

Cost. A file of a few hundred steps costs about 10 ms to encode and write (2 CPUs under
load; 25-30 ms before the caching below), ~3 ms of it the embedded blueprint (see
``blueprint="directory"``), plus a few us per recorded step. The parts that do not change
between episodes (the blueprint, the view coordinates, the airframe, the series names) are
built once per process and replayed into each file as finished chunks; the recording goes
to an in-memory sink (no file-writer thread) and reaches its file in one write.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import gymnasium as gym
import numpy as np

from gtm_gym.envs.layout import G_NAMES, TERM_NAMES
from gtm_gym.rerun.encode import Episode
from gtm_gym.rerun.writer import (
    BLUEPRINT_MODES,
    Writer,
    check_full_info,
    check_views,
    check_writable,
    episode_set,
)

__all__ = ["BLUEPRINT_MODES", "RerunRecorder", "VectorRerunRecorder"]


# --------------------------------------------------------------------- recorders
class RerunRecorder(gym.Wrapper):
    """Write selected episodes of a GTM env to rerun ``.rrd`` files (see the module docstring).

    Args:
        env: a (possibly wrapped) ``GTMStallRecovery*-v0`` single environment.
        path: a directory (created if missing; files ``episode_0003.rrd``) or a file ending
            in ``.rrd`` (records one episode, the first unless ``episodes`` names another).
        episodes: ``"all"`` or an iterable of episode indices (0 = the first reset).
        strict: rerun strict mode for this recorder's calls (errors raise instead of being
            logged); use it in tests.
        background: write each file on a worker thread so the next episode starts at once;
            ``close()`` (or ``wait()``) waits for the writes and re-raises their errors.
        blueprint: ``"embed"`` (default) puts the default layout in every file;
            ``"directory"`` writes it once as ``gtm_gym_full.rbl`` (or ``_longitudinal``)
            next to the recordings (open with ``rerun episode_0003.rrd gtm_gym_full.rbl``;
            saves ~3 ms per file); ``None`` writes no layout (the viewer picks one).

    Each recorded episode is buffered in numpy and sent column-wise when it ends
    (terminated, truncated, or cut short by ``reset``/``close``, then marked
    ``unfinished``), encoded in memory and written to a temporary file that is renamed
    into place. Every file is self-contained (blueprint, static data, all rows). The
    wrapper does not change observations, rewards or the trajectory. ``last_path`` is the
    last file written, ``written`` all of them (in the order they were finished).
    """

    def __init__(
        self,
        env: gym.Env,
        path: str | os.PathLike,
        episodes: str | Iterable[int] = "all",
        *,
        strict: bool = False,
        background: bool = False,
        blueprint: str | None = "embed",
    ) -> None:
        super().__init__(env)
        path = Path(path)
        self._single_file = path.suffix == ".rrd"
        self._episodes = episode_set(episodes, self._single_file, path, "RerunRecorder")
        self.path = path
        check_writable(path.parent if self._single_file else path, "RerunRecorder")
        uw = env.unwrapped
        check_full_info(uw, "RerunRecorder")
        self._variant = getattr(uw, "variant", "full")
        self._writer = Writer(self._variant, strict, background, blueprint)
        if blueprint == "directory":
            self._writer.write_blueprint(self.blueprint_path)
        self.strict = self._writer.strict
        self.background = self._writer.background
        self._episode = -1
        self._buf: Episode | None = None
        # The env's read-only live views (updated in place by every step): the same numbers
        # as info["flight"] / info["reward_terms"], read without building the dicts, and the
        # commands after the action map.
        check_views(uw, "RerunRecorder", "env")
        self._uw = uw
        self._rows = (uw.flight, uw.commands, uw.reward_terms)

    @property
    def written(self) -> list[Path]:
        return self._writer.written

    @property
    def last_path(self) -> Path | None:
        return self._writer.written[-1] if self._writer.written else None

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed=None, options=None):
        if self._buf is not None:
            self._finish("unfinished", None)
        obs, info = self.env.reset(seed=seed, options=options)
        self._episode += 1
        if self._episodes is None or self._episode in self._episodes:
            uw = self._uw
            self._rows = (uw.flight, uw.commands, uw.reward_terms)
            self._buf = Episode(
                uw.max_steps,
                len(uw.command_names),
                info["time_s"],
                list(info["flight"].values()),
                info.get("scenario", ""),
                info.get("initial_condition", {}),
                seed,
                f"episode {self._episode}",
            )
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        b = self._buf
        if b is not None:
            b.append(info["time_s"], *self._rows, reward)
            if terminated or truncated:
                self._finish(info["termination_reason"], info.get("episode_metrics"))
        return obs, reward, terminated, truncated, info

    def close(self):
        if self._buf is not None:
            self._finish("unfinished", None)
        self._writer.close()
        return super().close()

    # ---------------------------------------------------------------- writing
    @property
    def blueprint_path(self) -> Path:
        """Where ``blueprint="directory"`` puts the layout file."""
        d = self.path.parent if self._single_file else self.path
        return d / f"gtm_gym_{self._variant}.rbl"

    def episode_path(self, index: int) -> Path:
        return self.path if self._single_file else self.path / f"episode_{index:04d}.rrd"

    def wait(self) -> None:
        """Block until background writes are done (re-raising their errors)."""
        self._writer.wait()

    def _finish(self, reason: str, metrics: dict | None) -> None:
        b, self._buf = self._buf, None
        self._writer.submit(b, self.episode_path(self._episode), reason, metrics)


class VectorRerunRecorder(gym.vector.VectorWrapper):
    """Record chosen sub-environments of a :class:`GTMStallRecoveryVectorEnv` to ``.rrd``.

    Args:
        env: a ``GTMStallRecovery*-v0`` vector env (``gym.make_vec(...,
            vectorization_mode="vector_entry_point")``), possibly wrapped.
        out_dir: directory for the files ``env_002_episode_0003.rrd`` (created if missing).
        indices: the sub-env indices to record (default: all).
        episodes: ``"all"`` or an iterable of per-index episode numbers (0 = the episode
            started by ``reset``; later ones start at the autoresets).
        strict, background, blueprint: as for :class:`RerunRecorder`.

    One file per finished episode of each chosen index, with the same entities and values
    as :class:`RerunRecorder` on a single env (env ``i`` of a vector env reset with seed
    ``s`` is the single env reset with seed ``s + i``). The rows of the last step come from
    ``infos["final_info"]`` (``flight``, ``commands``, ``episode_metrics``), written by the
    vector env before its same-step autoreset (in NEXT_STEP or DISABLED mode from ``infos``
    itself; the next episode starts at the step, or the masked reset, that restarts env i);
    the others from the env's arrays after each step. Episodes still running at
    ``reset``/``close`` are written marked ``unfinished``.
    """

    def __init__(
        self,
        env: gym.vector.VectorEnv,
        out_dir: str | os.PathLike,
        indices: Iterable[int] | None = None,
        episodes: str | Iterable[int] = "all",
        *,
        strict: bool = False,
        background: bool = False,
        blueprint: str | None = "embed",
    ) -> None:
        super().__init__(env)
        uw = env.unwrapped
        check_views(uw, "VectorRerunRecorder", "vector env")
        check_full_info(uw, "VectorRerunRecorder")
        n = env.num_envs
        self.indices = tuple(range(n)) if indices is None else tuple(int(i) for i in indices)
        bad = [i for i in self.indices if not 0 <= i < n]
        if bad or len(set(self.indices)) != len(self.indices):
            raise ValueError(f"indices must be distinct and in [0, {n}), got {self.indices}")
        self.path = Path(out_dir)
        if self.path.suffix == ".rrd":
            raise ValueError(f"VectorRerunRecorder writes a directory, got {str(out_dir)!r}")
        self._episodes = episode_set(episodes, False, self.path, "VectorRerunRecorder")
        check_writable(self.path, "VectorRerunRecorder")
        self._variant = getattr(uw, "variant", "full")
        self._writer = Writer(self._variant, strict, background, blueprint)
        if blueprint == "directory":
            self._writer.write_blueprint(self.path / f"gtm_gym_{self._variant}.rbl")
        self._count = {i: -1 for i in self.indices}
        self._bufs: dict[int, Episode | None] = {i: None for i in self.indices}
        self._seeds: dict[int, int | None] = {i: None for i in self.indices}

    @property
    def written(self) -> list[Path]:
        return self._writer.written

    def episode_path(self, index: int, episode: int) -> Path:
        return self.path / f"env_{index:03d}_episode_{episode:04d}.rrd"

    def wait(self) -> None:
        """Block until background writes are done (re-raising their errors)."""
        self._writer.wait()

    def _start(self, i: int) -> None:
        self._count[i] += 1
        k = self._count[i]
        seed, self._seeds[i] = self._seeds[i], None
        if self._episodes is not None and k not in self._episodes:
            self._bufs[i] = None
            return
        uw = self.env.unwrapped
        episode = uw.episode
        ic = episode.initial_condition[i]
        self._bufs[i] = Episode(
            episode.max_steps,
            len(uw.command_names),
            float(episode.time_s[i]),
            uw.flight[i],
            ic.scenario if ic is not None else "",
            ic.as_dict() if ic is not None else {},
            seed,
            f"env {i}, episode {k}",
        )

    def _finish(self, i: int, reason: str, metrics) -> None:
        b, self._bufs[i] = self._bufs[i], None
        if b is not None:
            self._writer.submit(b, self.episode_path(i, self._count[i]), reason, metrics)

    def reset(self, *, seed=None, options=None):
        mask = (options or {}).get("reset_mask")  # only these envs restart
        for i in self.indices:
            if self._bufs[i] is not None and (mask is None or mask[i]):
                self._finish(i, "unfinished", None)
        obs, infos = self.env.reset(seed=seed, options=options)
        for i in self.indices:
            if mask is not None and not mask[i]:
                continue
            if isinstance(seed, (list, tuple)):
                self._seeds[i] = seed[i]
            else:
                self._seeds[i] = None if seed is None else seed + i
            self._start(i)
        return obs, infos

    def step(self, actions):
        uw = self.env.unwrapped
        same_step = uw.autoreset_mode == gym.vector.AutoresetMode.SAME_STEP
        restarted = set() if same_step else set(np.flatnonzero(uw.ended).tolist())
        obs, rew, terminated, truncated, infos = self.env.step(actions)
        G_, U_, T_, time_s = uw.flight, uw.commands, uw.reward_terms, uw.episode.time_s
        final = infos.get("final_info") if same_step else infos
        for i in self.indices:
            if i in restarted:  # NEXT_STEP: this step started env i's next episode
                self._start(i)
                continue
            done = bool(terminated[i] or truncated[i])
            b = self._bufs[i]
            if not done:
                if b is not None:
                    b.append(time_s[i], G_[i], U_[i], T_[i], rew[i])
                continue
            if b is not None:
                m = {k: v[i] for k, v in final["episode_metrics"].items()}
                g = [final["flight"][name][i] for name in G_NAMES]
                terms = [infos["reward_terms"][name][i] for name in TERM_NAMES]
                b.append(m["duration_s"], g, final["commands"][i], terms, rew[i])
                self._finish(i, str(infos["termination_reason"][i]), m)
            if same_step:
                self._start(i)  # the autoreset's new episode (its first row is in _G now)
        return obs, rew, terminated, truncated, infos

    def close(self, **kwargs):
        for i in self.indices:
            if self._bufs[i] is not None:
                self._finish(i, "unfinished", None)
        self._writer.close()
        return super().close(**kwargs)
