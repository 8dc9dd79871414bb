"""An episode's trajectory (:class:`Episode`) and its encoding into one ``.rrd`` file.

:func:`encode` builds the complete file in memory: the cached blueprint and static chunks
(:func:`templates`, built once per process), the 3D scene and the time series sent column
by column, and the text documents. The entities are listed in :mod:`gtm_gym.rerun.recorder`.
"""

from __future__ import annotations

import functools
import json
import math
import os
import tempfile
import uuid
from typing import Any

import numpy as np
import rerun as rr

from gtm_gym.envs.layout import TERM_NAMES, G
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

#: The velocity arrow spans this many seconds of flight.
VELOCITY_ARROW_S = 0.1


# ------------------------------------------------------------ cached rerun data
def series_names(variant: str) -> dict[str, tuple[str, ...]]:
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
def templates(variant: str) -> tuple[tuple, tuple]:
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
        for entity, names in series_names(variant).items():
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
class Episode:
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


def encode(
    ep: Episode,
    variant: str,
    reason: str,
    metrics: dict | None,
    strict: bool,
    embed_blueprint: bool = True,
) -> bytes:
    """The complete ``.rrd`` file of one episode (blueprint, static data, columns, footer)."""
    bp_chunks, static_chunks = templates(variant)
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


def _log_episode(rec: rr.RecordingStream, ep: Episode, variant: str, reason, metrics, strict):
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
    ic = jsonable(ep.ic)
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
            json.dumps(jsonable(metrics or {}), indent=1), media_type=rr.MediaType.TEXT
        ),
    )


def jsonable(x: Any) -> Any:
    """``x`` with numpy scalars as Python numbers and non-finite floats as strings (JSON)."""
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    return x
