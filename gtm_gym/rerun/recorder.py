"""Record episodes of the GTM environments to rerun ``.rrd`` files.

Coordinates. The model flies in north-east-down (NED) earth axes with altitude up. The
recording uses rerun's ``RIGHT_HAND_Z_UP`` view coordinates on ``/world`` with
``x = north``, ``y = -east`` (west) and ``z = altitude`` (m). The aircraft mesh is logged in
body axes (x forward, y right wing, z down), and its pose quaternion (x, y, z, w) is the body
-> world rotation ``q_x(180 deg) * q_nb(phi, theta, psi)``: the usual body -> NED Euler
(z-y-x) quaternion followed by the NED -> view flip (a half turn about north).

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

Only the single environment is supported (the vector env's infos do not carry the flight
quantities); to record env ``i`` of a vector env reset with seed ``s``, replay its actions on a
single env reset with seed ``s + i`` (the vector env documents that they are identical).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

import gymnasium as gym
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from gtm_gym.envs.core import TERM_NAMES, G

APPLICATION_ID = "gtm_gym"
TIMELINE = "sim_time"
VELOCITY_ARROW_S = 0.1

#: (entity, series names, G slots, scale) of the per-row flight series.
FLIGHT_SERIES = (
    ("/plots/airspeed", ("V (m/s)",), (G.V,), 1.0),
    (
        "/plots/angles",
        ("alpha", "beta", "gamma", "bank", "pitch", "heading"),
        (G.ALPHA, G.BETA, G.GAMMA, G.PHI, G.THETA, G.PSI),
        math.degrees(1.0),
    ),
    ("/plots/rates", ("p", "q", "r"), (G.P, G.Q, G.R), math.degrees(1.0)),
    ("/plots/altitude", ("altitude (m)",), (G.ALT,), 1.0),
    ("/plots/load_factor", ("nz (g)",), (G.NZ,), 1.0),
)
_SURFACES = {
    "full": (("aileron", G.XI), ("elevator", G.ETA), ("rudder", G.ZETA)),
    "longitudinal": (("elevator", G.ETA),),
}


# --------------------------------------------------------------------- geometry
def euler_quaternion_nb(phi, theta, psi) -> np.ndarray:
    """Body -> NED quaternions (..., 4) as (w, x, y, z) from z-y-x Euler angles (rad)."""
    cf, sf = np.cos(0.5 * phi), np.sin(0.5 * phi)
    ct, st = np.cos(0.5 * theta), np.sin(0.5 * theta)
    cp, sp = np.cos(0.5 * psi), np.sin(0.5 * psi)
    return np.stack(
        [
            cf * ct * cp + sf * st * sp,
            sf * ct * cp - cf * st * sp,
            cf * st * cp + sf * ct * sp,
            cf * ct * sp - sf * st * cp,
        ],
        axis=-1,
    )


def pose_from_g(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(positions (N, 3), quaternions (N, 4) xyzw) in view coordinates from rows of ``G``."""
    pos = np.column_stack([g[:, G.NORTH], -g[:, G.EAST], g[:, G.ALT]])
    w, x, y, z = np.moveaxis(euler_quaternion_nb(g[:, G.PHI], g[:, G.THETA], g[:, G.PSI]), -1, 0)
    # q_x(pi) * q with q_x(pi) = (w 0, x 1, y 0, z 0): (w, x, y, z) -> (-x, w, -z, y).
    return pos, np.column_stack([w, -z, y, -x])


def velocity_from_g(g: np.ndarray) -> np.ndarray:
    """Velocity vectors (N, 3) in view coordinates (m/s) from rows of ``G``."""
    v, a, b = g[:, G.V], g[:, G.ALPHA], g[:, G.BETA]
    vb = np.column_stack([v * np.cos(a) * np.cos(b), v * np.sin(b), v * np.sin(a) * np.cos(b)])
    f, t, p = g[:, G.PHI], g[:, G.THETA], g[:, G.PSI]
    cf, sf, ct, st, cp, sp = np.cos(f), np.sin(f), np.cos(t), np.sin(t), np.cos(p), np.sin(p)
    r = np.empty((len(g), 3, 3))  # body -> NED
    r[:, 0] = np.column_stack([ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp])
    r[:, 1] = np.column_stack([ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp])
    r[:, 2] = np.column_stack([-st, sf * ct, cf * ct])
    ned = np.einsum("nij,nj->ni", r, vb)
    return ned * np.array([1.0, -1.0, -1.0])


def aircraft_geometry() -> rr.Boxes3D:
    """The GTM T2 airframe at true scale as boxes in body axes (x fwd, y right, z down), m."""
    # centre (x, y, z), half size, colour: fuselage, wing, horizontal tail, fin, two engines.
    parts = [
        ((-0.10, 0.0, 0.0), (0.975, 0.10, 0.11), (200, 200, 210)),
        ((0.0, 0.0, 0.06), (0.14, 1.044, 0.015), (60, 90, 200)),
        ((-0.92, 0.0, -0.02), (0.09, 0.37, 0.01), (60, 90, 200)),
        ((-0.93, 0.0, -0.27), (0.11, 0.01, 0.17), (200, 50, 50)),
        ((0.12, 0.33, 0.12), (0.12, 0.04, 0.04), (80, 80, 80)),
        ((0.12, -0.33, 0.12), (0.12, 0.04, 0.04), (80, 80, 80)),
    ]
    return rr.Boxes3D(
        centers=[p[0] for p in parts],
        half_sizes=[p[1] for p in parts],
        colors=[p[2] for p in parts],
        fill_mode="solid",
    )


def blueprint(variant: str = "full") -> rrb.Blueprint:
    """The default layout: 3D view on the left, time series on the right."""

    def ts(origin: str, name: str) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(origin=origin, name=name)

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin="/world", name="Aircraft"),
                rrb.TextDocumentView(origin="/episode", name="Episode"),
                row_shares=[4, 1],
            ),
            rrb.Vertical(
                ts("/plots/angles", "Angles (deg)"),
                rrb.Horizontal(
                    ts("/plots/airspeed", "Airspeed"), ts("/plots/altitude", "Altitude")
                ),
                rrb.Tabs(
                    ts("/plots/rates", "Rates (deg/s)"),
                    ts("/plots/surfaces", "Surfaces (deg)"),
                    ts("/plots/thrust", "Thrust (N)"),
                    ts("/plots/load_factor", "Load factor"),
                ),
                rrb.Tabs(ts("/plots/reward", "Reward"), ts("/plots/reward_terms", "Reward terms")),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )


# --------------------------------------------------------------------- recorder
def _check_writable(directory: Path) -> None:
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".gtm_gym_probe_", dir=directory)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise PermissionError(
            f"RerunRecorder: cannot write recordings to {str(directory)!r}: {e.strerror or e}"
        ) from e


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    return x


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

    Each recorded episode is buffered in numpy and sent column-wise when it ends
    (terminated, truncated, or cut short by ``reset``/``close``, then marked
    ``unfinished``), written to a temporary file and renamed into place. The wrapper does
    not change observations, rewards or the trajectory. ``last_path`` is the last file written.
    """

    def __init__(
        self,
        env: gym.Env,
        path: str | os.PathLike,
        episodes: str | Iterable[int] = "all",
        *,
        strict: bool = False,
        background: bool = False,
    ) -> None:
        super().__init__(env)
        path = Path(path)
        self._single_file = path.suffix == ".rrd"
        if episodes == "all":
            self._episodes = None if not self._single_file else {0}
        elif isinstance(episodes, str):
            raise ValueError(f"episodes must be 'all' or a list of indices, got {episodes!r}")
        else:
            self._episodes = {int(i) for i in episodes}
            if self._single_file and len(self._episodes) != 1:
                raise ValueError(
                    f"RerunRecorder: a single file {str(path)!r} records one episode; "
                    f"got episodes={sorted(self._episodes)} (pass a directory instead)"
                )
        self.path = path
        _check_writable(path.parent if self._single_file else path)
        self.strict = bool(strict)
        self.background = bool(background)
        self._executor = None
        self._pending: list = []
        uw = env.unwrapped
        self._variant = getattr(uw, "variant", "full")
        self._blueprint = blueprint(self._variant)
        self._episode = -1
        self._buf: dict | None = None
        self.last_path: Path | None = None
        self.written: list[Path] = []

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed=None, options=None):
        if self._buf is not None:
            self._write("unfinished", None)
        obs, info = self.env.reset(seed=seed, options=options)
        self._episode += 1
        if self._episodes is None or self._episode in self._episodes:
            uw = self.env.unwrapped
            n = 64
            self._buf = {
                "n": 0,
                "t": np.empty(n + 1),
                "g": np.empty((n + 1, len(info["flight"]))),
                "cmd": np.empty((n, uw._U.shape[1])),
                "terms": np.empty((n, len(info["reward_terms"]))),
                "rew": np.empty(n),
                "scenario": info.get("scenario", ""),
                "ic": info.get("initial_condition", {}),
                "seed": seed,
            }
            self._buf["t"][0] = info["time_s"]
            self._buf["g"][0] = list(info["flight"].values())
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        b = self._buf
        if b is not None:
            k = b["n"]
            if k == len(b["rew"]):  # grow the buffers (doubling)
                for key in ("t", "g", "cmd", "terms", "rew"):
                    arr = b[key]
                    b[key] = np.concatenate([arr, np.empty_like(arr[: len(b["rew"])])])
            uw = self.env.unwrapped
            # The same numbers as info["flight"] / info["reward_terms"] (built from these
            # arrays), read without the dict; _U holds the commands after the action map.
            b["t"][k + 1] = info["time_s"]
            b["g"][k + 1] = uw._G[0]
            b["cmd"][k] = uw._U[0]
            b["terms"][k] = uw._TERMS[0]
            b["rew"][k] = reward
            b["n"] = k + 1
            if terminated or truncated:
                self._write(info["termination_reason"], info.get("episode_metrics"))
        return obs, reward, terminated, truncated, info

    def close(self):
        if self._buf is not None:
            self._write("unfinished", None)
        if self._executor is not None:
            self._executor.shutdown(wait=True)
            self._executor = None
        self.wait()
        return super().close()

    # ---------------------------------------------------------------- writing
    def episode_path(self, index: int) -> Path:
        return self.path if self._single_file else self.path / f"episode_{index:04d}.rrd"

    def wait(self) -> None:
        """Block until background writes are done (re-raising their errors)."""
        pending, self._pending = self._pending, []
        for fut in pending:
            fut.result()

    def _write(self, reason: str, metrics: dict | None) -> None:
        b, self._buf = self._buf, None
        if not self.background:
            self._write_now(b, self._episode, reason, metrics)
            return
        if self._executor is None:
            from concurrent.futures import ThreadPoolExecutor

            self._executor = ThreadPoolExecutor(1, thread_name_prefix="gtm_gym-rerun")
        self._pending = [f for f in self._pending if not f.done() or f.exception()]
        self._pending.append(
            self._executor.submit(self._write_now, b, self._episode, reason, metrics)
        )

    def _write_now(self, b: dict, episode: int, reason: str, metrics: dict | None) -> None:
        target = self.episode_path(episode)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        os.close(fd)
        try:
            rec = rr.RecordingStream(
                APPLICATION_ID,
                recording_id=f"gtm_gym-{os.getpid()}-{id(self)}-{episode}",
                send_properties=False,
            )
            rec.save(tmp, default_blueprint=self._blueprint)
            self._log_episode(rec, b, episode, reason, metrics)
            rec.flush()
            rec.disconnect()
            os.replace(tmp, target)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        self.last_path = target
        self.written.append(target)

    def _log_episode(
        self, rec: rr.RecordingStream, b: dict, episode: int, reason: str, metrics
    ) -> None:
        strict = self.strict or None
        n = b["n"]
        g = b["g"][: n + 1]
        t = b["t"][: n + 1]
        ts = t[1:]
        time = [rr.TimeColumn(TIMELINE, duration=t)]
        time_s = [rr.TimeColumn(TIMELINE, duration=ts)]

        def static(path, *arch):
            rec.log(path, *arch, static=True, strict=strict)

        def cols(path, index, values, names):
            static(path, rr.SeriesLines(names=list(names)))
            values = np.asarray(values, dtype=np.float64).reshape(len(values), -1)
            rec.send_columns(
                path, indexes=index, columns=rr.Scalars.columns(scalars=values), strict=strict
            )

        # 3D scene.
        pos, quat = pose_from_g(g)
        static("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP)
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
        static("/world/aircraft/body", aircraft_geometry())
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

        # Time series.
        for path, names, slots, scale in FLIGHT_SERIES:
            cols(path, time, g[:, list(slots)] * scale, names)
        if len(ts):
            gs = g[1:]
            cmd = b["cmd"][:n]
            surf = _SURFACES[self._variant]
            sv, sn = [], []
            for k, (name, slot) in enumerate(surf):
                sv += [np.degrees(cmd[:, k]), np.degrees(gs[:, slot])]
                sn += [f"{name} commanded", f"{name} actual"]
            cols("/plots/surfaces", time_s, np.column_stack(sv), sn)
            cols(
                "/plots/thrust",
                time_s,
                np.column_stack([cmd[:, -1], gs[:, G.THRUST]]),
                ("commanded", "actual"),
            )
            cols("/plots/reward_terms", time_s, b["terms"][:n], TERM_NAMES)
            cols("/plots/reward", time_s, b["rew"][:n], ("total",))

        # Text.
        ic = _jsonable(b["ic"])
        static(
            "/episode/scenario",
            rr.TextDocument(
                f"# Scenario `{b['scenario']}`\n\nepisode {episode}, seed {b['seed']}, "
                f"variant {self._variant}\n\n```json\n{json.dumps(ic, indent=1)}\n```",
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
