"""The rerun scene of a GTM episode: coordinates, airframe, poses, the default layout.

Shared by the file recorder (:mod:`gtm_gym.rerun.recorder`) and the live stream of
``render_mode="human"`` (:class:`LiveStream`, imported by the env's ``render()`` only when
that mode is used). Needs the ``rerun-sdk`` package (extra ``rerun``).

Coordinates. The model flies in north-east-down (NED) earth axes with altitude up. The
scene uses rerun's ``RIGHT_HAND_Z_UP`` view coordinates on ``/world`` with ``x = north``,
``y = -east`` (west) and ``z = altitude`` (m). The aircraft mesh is logged in body axes
(x forward, y right wing, z down), and its pose quaternion (x, y, z, w) is the body -> world
rotation ``q_x(180 deg) * q_nb(phi, theta, psi)``: the usual body -> NED Euler (z-y-x)
quaternion followed by the NED -> view flip (a half turn about north).
"""

from __future__ import annotations

import math

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from gtm_gym.dynamics import frames
from gtm_gym.envs.layout import G

APPLICATION_ID = "gtm_gym"
TIMELINE = "sim_time"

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
SURFACES = {
    "full": (("aileron", G.XI), ("elevator", G.ETA), ("rudder", G.ZETA)),
    "longitudinal": (("elevator", G.ETA),),
}


# --------------------------------------------------------------------- geometry
#: NED -> view coordinates: a half turn about north, q_x(pi) (scalar first).
_Q_VIEW_FROM_NED = np.array([0.0, 1.0, 0.0, 0.0])


def pose_from_g(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(positions (N, 3), quaternions (N, 4) xyzw) in view coordinates from rows of ``G``."""
    pos = np.column_stack([g[:, G.NORTH], -g[:, G.EAST], g[:, G.ALT]])
    q_nb = frames.quaternion_from_euler(g[:, G.PHI], g[:, G.THETA], g[:, G.PSI])
    q = frames.quaternion_multiply(_Q_VIEW_FROM_NED, q_nb)
    return pos, q[:, [1, 2, 3, 0]]


def velocity_from_g(g: np.ndarray) -> np.ndarray:
    """Velocity vectors (N, 3) in view coordinates (m/s) from rows of ``G``."""
    v, a, b = g[:, G.V], g[:, G.ALPHA], g[:, G.BETA]
    vb = np.column_stack([v * np.cos(a) * np.cos(b), v * np.sin(b), v * np.sin(a) * np.cos(b)])
    r = frames.dcm_from_euler(g[:, G.PHI], g[:, G.THETA], g[:, G.PSI])  # body -> NED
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


class LiveStream:
    """The ``render_mode="human"`` stream: a rerun viewer spawned on construction, one pose
    and a few series per :meth:`log` call (``g``: one row of flight quantities, :class:`G`)."""

    def __init__(self, variant: str = "full") -> None:
        self._rec = rr.RecordingStream(APPLICATION_ID)
        self._rec.spawn(default_blueprint=blueprint(variant))
        self._rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._rec.log("/world/aircraft/body", aircraft_geometry(), static=True)

    def log(self, g: np.ndarray, time_s: float) -> None:
        rec = self._rec
        rec.set_time(TIMELINE, duration=float(time_s))
        pos, quat = pose_from_g(g[None, :])
        rec.log("/world/aircraft", rr.Transform3D(translation=pos[0], quaternion=quat[0]))
        for name, k in (("airspeed", G.V), ("altitude", G.ALT), ("load_factor", G.NZ)):
            rec.log(f"/plots/{name}", rr.Scalars(float(g[k])))
        rec.log(
            "/plots/angles",
            rr.Scalars(np.degrees(g[[G.ALPHA, G.BETA, G.GAMMA, G.PHI, G.THETA, G.PSI]])),
        )

    def close(self) -> None:
        self._rec.flush()
        self._rec.disconnect()
