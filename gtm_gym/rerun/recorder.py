"""Record episodes of the GTM environments to rerun ``.rrd`` files.

Coordinates, airframe, poses and the default layout: :mod:`gtm_gym.rerun.scene`.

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

import functools
import json
import math
import os
import tempfile
import uuid
from collections.abc import Iterable
from pathlib import Path

import gymnasium as gym
import numpy as np
import rerun as rr

from gtm_gym._atomic import write_atomic
from gtm_gym.envs.layout import G_NAMES, TERM_NAMES, G
from gtm_gym.rerun.scene import (
    APPLICATION_ID,
    FLIGHT_SERIES,
    SURFACES,
    TIMELINE,
    aircraft_geometry,
    blueprint,
    pose_from_g,
    velocity_from_g,
)

VELOCITY_ARROW_S = 0.1
BLUEPRINT_MODES = ("embed", "directory", None)


# ------------------------------------------------------------ cached rerun data
def _series_names(variant: str) -> dict[str, tuple[str, ...]]:
    """The series names of every ``/plots`` entity (logged once as static SeriesLines)."""
    names = {path: tuple(n) for path, n, _, _ in FLIGHT_SERIES}
    surf = []
    for name, _ in SURFACES[variant]:
        surf += [f"{name} commanded", f"{name} actual"]
    names["/plots/surfaces"] = tuple(surf)
    names["/plots/thrust"] = ("commanded", "actual")
    names["/plots/reward_terms"] = tuple(TERM_NAMES)
    names["/plots/reward"] = ("total",)
    return names


@functools.lru_cache(maxsize=4)
def _templates(variant: str) -> tuple[tuple, tuple]:
    """(blueprint chunks, constant static chunks) of ``variant``, built once per process.

    Building the blueprint from Python costs 6-9 ms per file (29 chunks, one per view and
    container) and the constant archetypes about 1 ms; the finished chunks are replayed
    into each file with ``send_chunks`` instead (well under 1 ms). They are made by writing
    a template recording to a temporary file and reading its chunks back.
    """
    from rerun.chunk import RrdReader

    with tempfile.TemporaryDirectory(prefix="gtm_gym_rerun_") as d:
        path = os.path.join(d, "template.rrd")
        rec = rr.RecordingStream(
            APPLICATION_ID, recording_id="gtm_gym-template", send_properties=False
        )
        rec.save(path, default_blueprint=blueprint(variant))
        rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, strict=True)
        rec.log("/world/aircraft/body", aircraft_geometry(), static=True, strict=True)
        for entity, names in _series_names(variant).items():
            rec.log(entity, rr.SeriesLines(names=list(names)), static=True, strict=True)
        rec.flush()
        rec.disconnect()
        reader = RrdReader(path)
        bp = tuple(reader.stream(store=reader.blueprints()[0]).to_chunks())
        data = tuple(reader.stream().to_chunks())
    return bp, data


def _send_default_blueprint(rec: rr.RecordingStream, chunks) -> None:
    """``rec.send_blueprint(bp, make_active=False)`` from the cached chunks of ``bp``.

    The blueprint must be a store of its own (a blueprint stream); its memory sink is
    drained into ``rec``'s sink together with a "make default" activation command, as
    ``RecordingStream.save(path, default_blueprint=...)`` does.
    """
    from rerun import bindings

    # rerun-sdk 0.41 has no public constructor for a blueprint stream (pinned in the extra)
    bp_stream = rr.RecordingStream._from_native(  # noqa: SLF001
        bindings.new_blueprint(
            application_id=APPLICATION_ID,
            make_default=False,
            make_thread_default=False,
            default_enabled=True,
        )
    )
    memory = bp_stream.memory_recording()
    bp_stream.send_chunks(chunks)
    bindings.send_blueprint(
        memory.storage, make_active=False, make_default=True, recording=rec.to_native()
    )
    bp_stream.disconnect()  # else its sink (the blueprint, ~0.6 MiB) stays for good


@functools.lru_cache(maxsize=1)
def _scalars_descriptor():
    return next(iter(rr.Scalars.columns(scalars=np.zeros((1, 1))))).component_descriptor()


def _send_scalars(rec: rr.RecordingStream, path: str, timelines: dict, values) -> None:
    """``rec.send_columns(path, indexes, rr.Scalars.columns(scalars=values))``, 3x cheaper.

    Builds the ``list<double>`` column (one list of K values per row) directly in pyarrow
    and hands it to the binding ``send_columns`` ends in, skipping the archetype machinery
    (about 0.25 ms per call). The tests read the values back.
    """
    import pyarrow as pa
    from rerun import bindings

    v = np.ascontiguousarray(values, dtype=np.float64).reshape(len(values), -1)
    offsets = pa.array(np.arange(0, v.size + 1, v.shape[1], dtype=np.int32))
    column = pa.ListArray.from_arrays(offsets, pa.array(v.ravel()))
    bindings.send_arrow_chunk(
        path,
        timelines=timelines,
        components={_scalars_descriptor(): column},
        recording=rec.to_native(),
    )


# --------------------------------------------------------------------- episodes
class _Episode:
    """One episode's trajectory in preallocated numpy arrays (row 0 = the reset)."""

    __slots__ = ("n", "t", "g", "cmd", "terms", "rew", "scenario", "ic", "seed", "label")

    def __init__(self, capacity: int, n_ctrl: int, t0: float, g0, scenario, ic, seed, label):
        n = max(int(capacity), 16)
        self.n = 0
        self.t = np.empty(n + 1)
        self.g = np.empty((n + 1, G.N))
        self.cmd = np.empty((n, n_ctrl))
        self.terms = np.empty((n, len(TERM_NAMES)))
        self.rew = np.empty(n)
        self.t[0] = t0
        self.g[0] = g0
        self.scenario, self.ic, self.seed, self.label = scenario, ic, seed, label

    def append(self, t: float, g, cmd, terms, rew: float) -> None:
        k = self.n
        if k == len(self.rew):  # longer than the env's own step limit: grow (doubling)
            for key in ("t", "g", "cmd", "terms", "rew"):
                arr = getattr(self, key)
                setattr(self, key, np.concatenate([arr, np.empty_like(arr[:k])]))
        self.t[k + 1] = t
        self.g[k + 1] = g
        self.cmd[k] = cmd
        self.terms[k] = terms
        self.rew[k] = rew
        self.n = k + 1


def _cleanup_recordings() -> None:
    from rerun import bindings

    bindings.flush_and_cleanup_orphaned_recordings()


def _encode(
    ep: _Episode, variant: str, reason: str, metrics, strict: bool, embed_blueprint: bool = True
) -> bytes:
    """The complete ``.rrd`` file of one episode (blueprint, static data, columns, footer)."""
    bp_chunks, static_chunks = _templates(variant)
    rec = rr.RecordingStream(
        APPLICATION_ID, recording_id=f"gtm_gym-{uuid.uuid4().hex}", send_properties=False
    )
    # An in-memory sink: no file-writer thread per file, and the bytes go to the target in
    # one write (the file sink costs 2-3 ms to open and close).
    stream = rec.binary_stream()
    try:
        if embed_blueprint:
            _send_default_blueprint(rec, bp_chunks)
        rec.send_chunks(static_chunks)
        _log_episode(rec, ep, variant, reason, metrics, strict)
        data = stream.read(flush=True)
    finally:
        rec.disconnect()
        # rerun keeps every recording it made (and the blueprint one) in a process-wide
        # registry until it is swept; dropped ones are only disconnected, not freed, by
        # __del__: about 1 MiB per file kept for good. Drop ours and sweep.
        del rec, stream
        _cleanup_recordings()
    if not data:
        raise RuntimeError("rerun produced an empty recording")
    return data


def _log_episode(rec: rr.RecordingStream, ep: _Episode, variant: str, reason, metrics, strict):
    strict = strict or None
    n = ep.n
    g = ep.g[: n + 1]
    t = ep.t[: n + 1]
    ts = t[1:]
    time = [rr.TimeColumn(TIMELINE, duration=t)]
    time_s = [rr.TimeColumn(TIMELINE, duration=ts)]
    arrow_time = {TIMELINE: time[0].as_arrow_array()}
    arrow_time_s = {TIMELINE: time_s[0].as_arrow_array()}

    def static(path, *arch):
        rec.log(path, *arch, static=True, strict=strict)

    def cols(path, index, values):
        _send_scalars(rec, path, index, values)

    # 3D scene (view coordinates and the airframe come from the cached static chunks).
    pos, quat = pose_from_g(g)
    lo, hi = pos[:, :2].min(axis=0) - 200.0, pos[:, :2].max(axis=0) + 200.0
    static(
        "/world/ground",
        rr.Boxes3D(
            centers=[[*(0.5 * (lo + hi)), -0.5]],
            half_sizes=[[*(0.5 * (hi - lo)), 0.5]],
            colors=[(90, 140, 70)],
            fill_mode="solid",
        ),
    )
    static("/world/path", rr.LineStrips3D([pos], colors=[(255, 200, 0)], radii=[0.15]))
    rec.send_columns(
        "/world/aircraft",
        indexes=time,
        columns=rr.Transform3D.columns(translation=pos, quaternion=quat),
        strict=strict,
    )
    vel = velocity_from_g(g) * VELOCITY_ARROW_S
    rec.send_columns(
        "/world/velocity",
        indexes=time,
        columns=rr.Arrows3D.columns(vectors=vel, origins=pos),
        strict=strict,
    )

    # Time series (series names come from the cached static chunks).
    for path, _, slots, scale in FLIGHT_SERIES:
        cols(path, arrow_time, g[:, list(slots)] * scale)
    if len(ts):
        gs = g[1:]
        cmd = ep.cmd[:n]
        sv = []
        for k, (_, slot) in enumerate(SURFACES[variant]):
            sv += [np.degrees(cmd[:, k]), np.degrees(gs[:, slot])]
        cols("/plots/surfaces", arrow_time_s, np.column_stack(sv))
        cols("/plots/thrust", arrow_time_s, np.column_stack([cmd[:, -1], gs[:, G.THRUST]]))
        cols("/plots/reward_terms", arrow_time_s, ep.terms[:n])
        cols("/plots/reward", arrow_time_s, ep.rew[:n])

    # Text.
    ic = _jsonable(ep.ic)
    static(
        "/episode/scenario",
        rr.TextDocument(
            f"# Scenario `{ep.scenario}`\n\n{ep.label}, seed {ep.seed}, variant {variant}"
            f"\n\n```json\n{json.dumps(ic, indent=1)}\n```",
            media_type=rr.MediaType.MARKDOWN,
        ),
    )
    static(
        "/episode/termination",
        rr.TextDocument(f"termination reason: {reason}; {len(ts)} steps, {t[-1]:.2f} s"),
    )
    static(
        "/episode/metrics",
        rr.TextDocument(
            json.dumps(_jsonable(metrics or {}), indent=1), media_type=rr.MediaType.TEXT
        ),
    )


# --------------------------------------------------------------------- writing
def _check_views(uw, who: str, what: str) -> None:
    """The env must offer the read-only views of :mod:`gtm_gym.envs.views`."""
    for attr in ("flight", "commands", "reward_terms", "episode", "command_names"):
        if not hasattr(uw, attr):
            raise TypeError(f"{who} needs a GTMStallRecovery {what}, got {type(uw)!r}")


def _check_writable(directory: Path, who: str) -> None:
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".gtm_gym_probe_", dir=directory)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise PermissionError(
            f"{who}: cannot write recordings to {str(directory)!r}: {e.strerror or e}"
        ) from e


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    return x


class _Writer:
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
        _templates(variant)  # build the cached blueprint and static chunks now

    def submit(self, ep: _Episode, target: Path, reason: str, metrics) -> None:
        if not self.background:
            self._write(ep, target, reason, metrics)
            return
        if self._executor is None:
            from concurrent.futures import ThreadPoolExecutor

            self._executor = ThreadPoolExecutor(1, thread_name_prefix="gtm_gym-rerun")
        self._pending = [f for f in self._pending if not f.done() or f.exception()]
        self._pending.append(self._executor.submit(self._write, ep, target, reason, metrics))

    def _write(self, ep: _Episode, target: Path, reason: str, metrics) -> None:
        data = _encode(ep, self.variant, reason, metrics, self.strict, self.embed_blueprint)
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


def _episode_set(episodes, single_file: bool, path: Path, who: str):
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
        self._episodes = _episode_set(episodes, self._single_file, path, "RerunRecorder")
        self.path = path
        _check_writable(path.parent if self._single_file else path, "RerunRecorder")
        uw = env.unwrapped
        _check_full_info(uw, "RerunRecorder")
        self._variant = getattr(uw, "variant", "full")
        self._writer = _Writer(self._variant, strict, background, blueprint)
        if blueprint == "directory":
            self._writer.write_blueprint(self.blueprint_path)
        self.strict = self._writer.strict
        self.background = self._writer.background
        self._episode = -1
        self._buf: _Episode | None = None
        # The env's read-only live views (updated in place by every step): the same numbers
        # as info["flight"] / info["reward_terms"], read without building the dicts, and the
        # commands after the action map.
        _check_views(uw, "RerunRecorder", "env")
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
            self._buf = _Episode(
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


def _check_full_info(uw, who: str) -> None:
    if getattr(uw, "config", {}).get("info", "full") != "full":
        raise ValueError(f"{who} reads the per-step info: make the env with info='full'")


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
        _check_views(uw, "VectorRerunRecorder", "vector env")
        _check_full_info(uw, "VectorRerunRecorder")
        n = env.num_envs
        self.indices = tuple(range(n)) if indices is None else tuple(int(i) for i in indices)
        bad = [i for i in self.indices if not 0 <= i < n]
        if bad or len(set(self.indices)) != len(self.indices):
            raise ValueError(f"indices must be distinct and in [0, {n}), got {self.indices}")
        self.path = Path(out_dir)
        if self.path.suffix == ".rrd":
            raise ValueError(f"VectorRerunRecorder writes a directory, got {str(out_dir)!r}")
        self._episodes = _episode_set(episodes, False, self.path, "VectorRerunRecorder")
        _check_writable(self.path, "VectorRerunRecorder")
        self._variant = getattr(uw, "variant", "full")
        self._writer = _Writer(self._variant, strict, background, blueprint)
        if blueprint == "directory":
            self._writer.write_blueprint(self.path / f"gtm_gym_{self._variant}.rbl")
        self._count = {i: -1 for i in self.indices}
        self._bufs: dict[int, _Episode | None] = {i: None for i in self.indices}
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
        self._bufs[i] = _Episode(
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
