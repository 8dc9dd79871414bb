"""A classical stall / upset recovery controller on the environment's observations.

The textbook recovery sequence (FAA AC 120-109A, Airplane Upset Recovery Training Aid):

1. **Unload**: reduce the angle of attack below about 10 deg. In the seed model's deep stall
   (alpha 35-40 deg, full nose-up elevator) the elevator's own lift dominates its pitching
   moment, so a full push sends the load factor below -1 g within a second; the controller
   instead eases the elevator to a fixed, still nose-up setting (``eta_unload``) above
   ``alpha_deep`` and lets the nose fall, with more nose-up if the load factor sags.
2. **Roll** wings level (aileron proportional to bank, from ``sin_phi``/``cos_phi``, plus
   roll-rate damping); rudder damps yaw rate and sideslip.
3. **Power**: throttle up when slow, idle when fast or steep nose-down (overspeed risk).
4. **Pull out**: an outer flight-path loop asks for a load factor (limited to ~2 g, and to
   less while banked), an alpha command follows from it, and the elevator tracks the alpha
   command with pitch-rate damping; alpha is capped below the stall.

:class:`BaselinePolicy` has the interface of an SB3 model: ``predict(obs, deterministic=True)
-> (action, None)``, batched over a leading axis. It reads the observation by name
(``env.observation_names``) and needs ``observation="full"`` (it uses alpha and gamma).

    >>> import gymnasium as gym, gtm_gym
    >>> env = gym.make("GTMStallRecoveryLongitudinal-v0", scenario="deep_stall")
    >>> policy = BaselinePolicy(env.unwrapped.observation_names, "longitudinal")
    >>> obs, _ = env.reset(seed=0)
    >>> action, _ = policy.predict(obs)
    >>> action.shape
    (2,)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gtm_gym.dynamics import frames
from gtm_gym.envs.layout import V_OFFSET, V_SCALE

DEG = math.pi / 180.0


@dataclass(frozen=True)
class BaselineGains:
    """Controller gains and limits (angles in rad, speeds in m/s)."""

    alpha_unload: float = 10.0 * DEG
    """Above this alpha the controller only unloads (elevator ``eta_unload``)."""
    alpha_deep: float = 20.0 * DEG
    """Above this alpha (deep stall) the elevator is set to ``eta_unload`` instead of tracking."""
    eta_unload: float = -0.4
    """Elevator (action units, negative = nose up) while unloading."""
    nz_floor: float = 0.4
    k_nz_protect: float = 1.5
    alpha_push: float = 4.0 * DEG
    """Alpha commanded while unloading (alpha above ``alpha_unload``)."""
    eta_trim0: float = -0.25
    """Elevator of roughly 1 g flight at ``alpha_trim``."""
    eta_trim_slope: float = -2.6
    """Elevator per rad of trim alpha."""
    alpha_max: float = 9.0 * DEG
    """Cap on the pull-out alpha command (below the 16 deg stall)."""
    alpha_min: float = 0.5 * DEG
    alpha_trim: float = 4.0 * DEG
    """Alpha of roughly 1 g at the target speed (feed-forward of the pull-out)."""
    k_alpha: float = 2.0
    """Elevator (action units) per rad of alpha error (positive pushes nose down)."""
    k_q: float = 1.0
    """Elevator per rad/s of pitch rate."""
    k_gamma: float = 2.0
    """Load factor per rad of flight-path error."""
    k_nz_alpha: float = 6.0 * DEG
    """Alpha per g of load-factor demand above 1 g."""
    k_nz: float = 0.15
    """Elevator per g of load-factor error in the pull-out."""
    nz_max: float = 2.0
    nz_min: float = 0.3
    gamma_ref: float = 2.0 * DEG
    k_phi: float = 1.2
    k_p: float = 0.4
    k_r: float = 1.0
    k_beta: float = 1.0
    v_target: float = 35.0
    v_fast: float = 50.0
    k_v: float = 0.25


class BaselinePolicy:
    """Unload, roll, power, pull out; ``predict(obs) -> (action, None)`` like an SB3 model."""

    def __init__(
        self,
        observation_names: Sequence[str],
        variant: str = "longitudinal",
        gains: BaselineGains | None = None,
    ) -> None:
        if variant not in ("full", "longitudinal"):
            raise ValueError(f"variant must be 'full' or 'longitudinal', got {variant!r}")
        names = tuple(observation_names)
        need = ["V", "alpha", "gamma", "q", "nz"]
        if variant == "full":
            need += ["beta", "sin_phi", "cos_phi", "p", "r"]
        missing = [n for n in need if n not in names]
        if missing:
            raise ValueError(
                f"BaselinePolicy needs observation='full' (missing {missing} in the "
                f"observation {names}); make the env with observation='full'"
            )
        self.variant = variant
        self.gains = gains or BaselineGains()
        self.idx = {n: names.index(n) for n in names}
        self.n_obs = len(names)

    def _col(self, obs: np.ndarray, name: str) -> np.ndarray:
        return obs[:, self.idx[name]].astype(np.float64)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs = obs.reshape(-1, self.n_obs)
        g = self.gains
        V = self._col(obs, "V") * V_SCALE + V_OFFSET
        alpha = self._col(obs, "alpha")
        gamma = self._col(obs, "gamma")
        q = self._col(obs, "q")
        nz = self._col(obs, "nz") + 1.0
        if self.variant == "full":
            # libm's atan2 (numpy's differs in the last bit on AVX-512 CPUs)
            phi = frames.arctan2(self._col(obs, "sin_phi"), self._col(obs, "cos_phi"))
            cphi = np.cos(phi)
        else:
            phi = np.zeros_like(V)
            cphi = np.ones_like(V)

        # pull-out: flight-path loop -> load-factor demand (limited) -> alpha command
        nz_cmd = np.cos(gamma) * np.maximum(cphi, 0.0) + g.k_gamma * (g.gamma_ref - gamma)
        nz_hi = np.where(np.abs(phi) < 45 * DEG, g.nz_max, 1.0 + (g.nz_max - 1.0) * 0.3)
        nz_cmd = np.clip(nz_cmd, g.nz_min, nz_hi)
        # the commanded alpha also backs off when the measured load factor is near the limit
        # alpha per g falls with dynamic pressure: scale by (v_target / V)^2
        q_scale = np.clip((g.v_target / np.maximum(V, 1.0)) ** 2, 0.2, 2.0)
        alpha_cmd = g.alpha_trim * q_scale + g.k_nz_alpha * q_scale * (nz_cmd - 1.0)
        alpha_cmd -= g.k_nz_alpha * np.maximum(nz - g.nz_max, 0.0) * 2.0
        # beyond 90 deg of bank: unload (no pull while inverted)
        alpha_cmd = np.where(np.abs(phi) > 90 * DEG, 0.0, alpha_cmd)
        alpha_cmd = np.clip(alpha_cmd, g.alpha_min, g.alpha_max)
        alpha_cmd = np.where(alpha > g.alpha_unload, np.minimum(alpha_cmd, g.alpha_push), alpha_cmd)
        # elevator: trim feed-forward for the commanded alpha, alpha error, pitch damping
        trim = g.eta_trim0 + g.eta_trim_slope * (alpha_cmd - g.alpha_trim)
        track = trim + g.k_alpha * (alpha - alpha_cmd) + g.k_q * q
        # load-factor error: corrects the trim estimate at high speed (nose up = negative)
        track = track - g.k_nz * (nz_cmd - nz) * (alpha < g.alpha_unload)
        # unload first: above alpha_unload the elevator's own (negative) lift dominates, so
        # a full push drops the load factor below -1 g; ease the nose-up elevator off to a
        # fixed unload setting instead, with more nose-up if the load factor sags
        unload = g.eta_unload - g.k_nz_protect * np.maximum(g.nz_floor - nz, 0.0)
        elevator = np.where(alpha > g.alpha_deep, unload, track)
        # load-factor protection in the pull-out (nose down = positive elevator)
        elevator = elevator + g.k_nz_protect * np.maximum(nz - g.nz_max, 0.0)
        elevator = elevator - g.k_nz_protect * np.maximum(g.nz_floor - nz, 0.0) * (
            alpha <= g.alpha_deep
        )

        # power
        throttle = g.k_v * (g.v_target - V)
        throttle = np.where(V > g.v_fast, -1.0, throttle)
        throttle = np.where((gamma < -5 * DEG) & (V > g.v_target), -1.0, throttle)

        if self.variant == "full":
            p = self._col(obs, "p")
            r = self._col(obs, "r")
            beta = self._col(obs, "beta")
            aileron = g.k_phi * phi + g.k_p * p
            # roll only once unloaded enough for the ailerons to work; always damp
            aileron = np.where(alpha > g.alpha_unload + 5 * DEG, g.k_p * p, aileron)
            rudder = g.k_r * r + g.k_beta * beta
            action = np.stack([aileron, elevator, rudder, throttle], axis=1)
        else:
            action = np.stack([elevator, throttle], axis=1)
        action = np.clip(action, -1.0, 1.0).astype(np.float32)
        return (action[0] if single else action), None
