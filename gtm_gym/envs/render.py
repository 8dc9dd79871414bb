"""Rendering of :class:`~gtm_gym.envs.single.GTMStallRecoveryEnv`.

``render_mode="rgb_array"`` draws a fixed-size ``(240, 480, 3)`` uint8 frame with numpy only
(no matplotlib, no Pillow): on the left an attitude indicator (horizon rotated by the bank
angle and shifted by the pitch angle, 4 px per degree, pitch ladder every 10 deg), on the
right a side view of the aircraft (silhouette and body axis at the pitch angle, the velocity
vector at the flight-path angle with its length proportional to airspeed, an arc marking
the angle of attack, red above 12 deg, and an altitude-change bar). Frames work with
Gymnasium's ``RecordVideo``.

``render_mode="human"`` streams each step to a rerun viewer spawned on the first call. Without
a display (no ``$DISPLAY``/``$WAYLAND_DISPLAY``) it logs one warning and draws nothing: record a
file with :class:`gtm_gym.rerun.RerunRecorder` and view it elsewhere.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from gtm_gym.envs.layout import EP, G

HEIGHT, WIDTH = 240, 480
PANEL = 240
_PX_PER_DEG = 4.0
_SKY = np.array([70, 130, 200], dtype=np.uint8)
_GROUND = np.array([140, 95, 50], dtype=np.uint8)
_SIDE_SKY = np.array([200, 220, 240], dtype=np.uint8)
_WHITE = np.array([255, 255, 255], dtype=np.uint8)
_BLACK = np.array([0, 0, 0], dtype=np.uint8)
_YELLOW = np.array([255, 210, 0], dtype=np.uint8)
_RED = np.array([220, 30, 30], dtype=np.uint8)
_GREEN = np.array([20, 150, 40], dtype=np.uint8)
_BLUE = np.array([30, 60, 200], dtype=np.uint8)
_GREY = np.array([90, 90, 90], dtype=np.uint8)

# Side-view silhouette of the GTM in body axes (x forward, z up), metres.
_SILHOUETTE = np.array(
    [
        [1.0, 0.0],
        [0.8, 0.09],
        [0.3, 0.12],
        [-0.7, 0.10],
        [-0.95, 0.45],
        [-1.05, 0.45],
        [-1.0, 0.02],
        [-0.95, -0.05],
        [0.3, -0.1],
        [0.8, -0.08],
    ]
)
_SCALE_PX_PER_M = 45.0


def has_display() -> bool:
    """True if an X11 or Wayland display is available."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


# ----------------------------------------------------------------- rasterisation
_YY, _XX = np.mgrid[0:PANEL, 0:PANEL].astype(np.float64)
_XX += 0.5
_YY += 0.5


def fill_convex(img: np.ndarray, pts: np.ndarray, color: np.ndarray) -> None:
    """Fill the convex polygon ``pts`` (k, 2) of (x, y) pixel coordinates on ``img`` in place."""
    h, w = img.shape[:2]
    x0 = max(int(math.floor(pts[:, 0].min())), 0)
    x1 = min(int(math.ceil(pts[:, 0].max())) + 1, w)
    y0 = max(int(math.floor(pts[:, 1].min())), 0)
    y1 = min(int(math.ceil(pts[:, 1].max())) + 1, h)
    if x0 >= x1 or y0 >= y1:
        return
    xx = _XX[y0:y1, x0:x1] if w == PANEL and h == PANEL else None
    if xx is None:
        yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float64) + 0.5
    else:
        yy = _YY[y0:y1, x0:x1]
    nxt = np.roll(pts, -1, axis=0)
    cross = (nxt[:, 0] - pts[:, 0])[:, None, None] * (yy - pts[:, 1, None, None]) - (
        nxt[:, 1] - pts[:, 1]
    )[:, None, None] * (xx - pts[:, 0, None, None])
    inside = np.all(cross >= 0, axis=0) | np.all(cross <= 0, axis=0)
    img[y0:y1, x0:x1][inside] = color


def draw_line(img: np.ndarray, p0, p1, color: np.ndarray, width: float = 2.0) -> None:
    """A line of ``width`` pixels from ``p0`` to ``p1`` (x, y), as a filled quad."""
    p0 = np.asarray(p0, dtype=np.float64)
    p1 = np.asarray(p1, dtype=np.float64)
    d = p1 - p0
    n = math.hypot(d[0], d[1])
    if n < 1e-9:
        d = np.array([1.0, 0.0])
        n = 1.0
    perp = np.array([-d[1], d[0]]) / n * (0.5 * width)
    along = d / n * 0.5
    fill_convex(
        img,
        np.array([p0 - along + perp, p1 + along + perp, p1 + along - perp, p0 - along - perp]),
        color,
    )


def _dots(img, pts, color, radius=1.5):
    for x, y in pts:
        fill_convex(
            img,
            np.array(
                [
                    [x - radius, y - radius],
                    [x + radius, y - radius],
                    [x + radius, y + radius],
                    [x - radius, y + radius],
                ]
            ),
            color,
        )


# ------------------------------------------------------------------------ panels
_CX = _CY = PANEL / 2.0
_BEZEL = (_XX - _CX) ** 2 + (_YY - _CY) ** 2 > (PANEL / 2.0 - 6.0) ** 2


def attitude_indicator(phi: float, theta: float) -> np.ndarray:
    """(240, 240, 3) attitude indicator for bank ``phi`` and pitch ``theta`` (rad)."""
    img = np.empty((PANEL, PANEL, 3), dtype=np.uint8)
    # The world rolls opposite to the aircraft: the horizon frame is the screen rotated by -phi.
    c, s = math.cos(phi), -math.sin(phi)
    shift = math.degrees(theta) * _PX_PER_DEG  # nose up moves the horizon down
    dx, dy = _XX - _CX, _YY - _CY
    v = -s * dx + c * dy  # coordinate below the horizon-frame axis through the centre
    img[:] = _SKY
    img[v > shift] = _GROUND

    def to_screen(u, w):  # horizon-frame (u right, w down) -> screen (x, y)
        return (_CX + c * u - s * w, _CY + s * u + c * w)

    draw_line(img, to_screen(-200, shift), to_screen(200, shift), _WHITE, 2.0)
    for k in range(-9, 10):  # pitch ladder every 10 deg (long lines every 20 deg)
        w = shift - k * 10.0 * _PX_PER_DEG
        half = 22.0 if k % 2 == 0 else 12.0
        if k != 0 and abs(w) < PANEL:
            draw_line(img, to_screen(-half, w), to_screen(half, w), _WHITE, 1.5)
    # Bank pointer: a triangle on the rolling sky against the fixed index at the top.
    fill_convex(
        img, np.array([to_screen(0, -100), to_screen(6, -112), to_screen(-6, -112)]), _WHITE
    )
    # Fixed aircraft symbol.
    draw_line(img, (_CX - 50, _CY), (_CX - 15, _CY), _YELLOW, 4.0)
    draw_line(img, (_CX + 15, _CY), (_CX + 50, _CY), _YELLOW, 4.0)
    _dots(img, [(_CX, _CY)], _YELLOW, 3.0)
    img[_BEZEL] = _BLACK
    draw_line(img, (_CX, 4), (_CX, 14), _YELLOW, 2.0)
    return img


def side_view(theta: float, gamma: float, alpha: float, v: float, alt_change: float) -> np.ndarray:
    """(240, 240, 3) side view: body axis at ``theta``, velocity at ``gamma`` (rad)."""
    img = np.empty((PANEL, PANEL, 3), dtype=np.uint8)
    img[:] = _SIDE_SKY
    cx, cy = PANEL / 2.0, PANEL / 2.0
    # Horizon reference (dashed).
    for x in range(0, PANEL, 16):
        draw_line(img, (x, cy), (x + 8, cy), _GREY, 1.0)
    c, s = math.cos(theta), math.sin(theta)
    sil = _SILHOUETTE * _SCALE_PX_PER_M
    pts = np.column_stack(
        [cx + c * sil[:, 0] - s * sil[:, 1], cy - (s * sil[:, 0] + c * sil[:, 1])]
    )
    # The silhouette is not convex: fuselage and fin as two convex parts.
    fill_convex(img, pts[[0, 1, 2, 3, 6, 7, 8, 9]], _GREY)
    fill_convex(img, pts[[3, 4, 5, 6]], _GREY)
    draw_line(img, (cx - 95 * c, cy + 95 * s), (cx + 95 * c, cy - 95 * s), _BLACK, 1.5)
    # Velocity vector: length ~ airspeed (60 m/s -> 100 px).
    length = min(max(v, 0.0), 80.0) / 60.0 * 100.0
    cg, sg = math.cos(gamma), math.sin(gamma)
    tip = (cx + length * cg, cy - length * sg)
    draw_line(img, (cx, cy), tip, _BLUE, 3.0)
    head = np.array(
        [
            tip,
            (tip[0] - 10 * cg + 5 * sg, tip[1] + 10 * sg + 5 * cg),
            (tip[0] - 10 * cg - 5 * sg, tip[1] + 10 * sg - 5 * cg),
        ]
    )
    fill_convex(img, head, _BLUE)
    # Alpha arc between velocity and body axis (radius 60 px) and gamma arc from the horizon.
    a_color = _RED if abs(alpha) > math.radians(12.0) else _GREEN
    ang = np.linspace(gamma, theta, max(int(abs(math.degrees(theta - gamma)) / 3) + 2, 2))
    _dots(img, np.column_stack([cx + 60 * np.cos(ang), cy - 60 * np.sin(ang)]), a_color, 2.0)
    ang = np.linspace(0.0, gamma, max(int(abs(math.degrees(gamma)) / 3) + 2, 2))
    _dots(img, np.column_stack([cx + 80 * np.cos(ang), cy - 80 * np.sin(ang)]), _BLUE, 1.5)
    # Altitude change bar at the right edge (+-200 m full scale), green up, red down.
    h = float(np.clip(alt_change / 200.0, -1.0, 1.0)) * 100.0
    y0, y1 = sorted((cy, cy - h))
    fill_convex(
        img,
        np.array([[226, y0], [236, y0], [236, y1 + 1], [226, y1 + 1]]),
        _GREEN if h >= 0 else _RED,
    )
    draw_line(img, (222, cy), (240, cy), _BLACK, 1.0)
    return img


def draw_frame(g: np.ndarray, ep: np.ndarray) -> np.ndarray:
    """The (240, 480, 3) uint8 frame for flight quantities ``g`` and accumulators ``ep``."""
    frame = np.empty((HEIGHT, WIDTH, 3), dtype=np.uint8)
    frame[:, :PANEL] = attitude_indicator(float(g[G.PHI]), float(g[G.THETA]))
    frame[:, PANEL:] = side_view(
        float(g[G.THETA]),
        float(g[G.GAMMA]),
        float(g[G.ALPHA]),
        float(g[G.V]),
        float(g[G.ALT] - ep[EP.ALT0]),
    )
    frame[:, PANEL - 1 : PANEL + 1] = _BLACK
    return frame


class Renderer:
    """Renders one aircraft; see the module docstring. ``render(g, ep)`` per call."""

    def __init__(self, render_mode: str, variant: str = "full") -> None:
        if render_mode not in ("rgb_array", "human"):
            raise ValueError(f"render_mode must be 'rgb_array' or 'human', got {render_mode!r}")
        self.render_mode = render_mode
        self.variant = variant
        self._rec: Any = None  # the rerun LiveStream of human mode, made on first use
        self._warned = False

    def render(self, g: np.ndarray, ep: np.ndarray):
        if self.render_mode == "rgb_array":
            return draw_frame(g, ep)
        self._render_human(g, ep)
        return None

    def _render_human(self, g: np.ndarray, ep: np.ndarray) -> None:
        if self._rec is None:
            if self._warned:
                return
            if not has_display():
                import gymnasium as gym

                gym.logger.warn(
                    "render_mode='human' needs a display for the rerun viewer; none found "
                    "($DISPLAY/$WAYLAND_DISPLAY unset). Record a file with "
                    "gtm_gym.rerun.RerunRecorder and open it with `rerun FILE.rrd`."
                )
                self._warned = True
                return
            # the optional rerun layer, loaded only when this mode is used (extra "rerun")
            try:
                from gtm_gym.rerun.scene import LiveStream
            except ImportError as e:
                raise ImportError(
                    "render_mode='human' needs rerun-sdk: pip install 'gtm-gym[rerun]'"
                ) from e

            self._rec = LiveStream(self.variant)
        self._rec.log(g, float(ep[EP.T]))

    def close(self) -> None:
        if self._rec is not None:
            self._rec.close()
            self._rec = None
