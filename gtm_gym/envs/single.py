"""GTMStallRecovery-v0 and GTMStallRecoveryLongitudinal-v0: the single environments."""

from __future__ import annotations

import copy
import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from gtm_gym.dynamics.models import FullModel, LongitudinalModel
from gtm_gym.envs import core
from gtm_gym.envs import perturbation as pert
from gtm_gym.envs.docs import ENV_DOC
from gtm_gym.envs.layout import CF, END, END_NAMES, EP, G_NAMES, TERM_NAMES
from gtm_gym.envs.packed import PackedState
from gtm_gym.envs.scenarios import InitialCondition, Sampler
from gtm_gym.envs.setup import (
    MAX_DRAWS,
    STATE_DRAWS_PER_PERTURBATION,
    Setup,
    check_curriculum,
    check_scenario,
    episode_metrics,
    reset_options,
)
from gtm_gym.envs.views import EpisodeStatus

if TYPE_CHECKING:  # imported by render() only (it loads the drawing code)
    from gtm_gym.envs.render import Renderer

_RUNNING, _TIME_LIMIT = int(END.RUNNING), int(END.TIME_LIMIT)


class GTMStallRecoveryEnv(PackedState, gym.Env):
    __doc__ = ENV_DOC
    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20}
    variant = "full"

    def __init__(self, config: str | os.PathLike | Mapping | None = None, **kwargs: Any) -> None:
        self._setup = s = Setup(self.variant, config, kwargs)
        self.config = s.cfg
        self.render_mode = s.cfg["render_mode"]
        self.metadata = dict(self.metadata, render_fps=int(round(s.cfg["agent_hz"])))
        self.action_space = s.action_space
        self.observation_space = s.observation_space
        self.observation_names = s.obs_names
        self.dt = s.dt_agent
        self._sampler = Sampler(s.cfg["scenario"], self.variant, s.equilibrium)
        self._curriculum = s.cfg["curriculum"]
        self._row0 = np.zeros(1, dtype=np.int64)
        self._code0 = np.zeros(1, dtype=np.int64)
        self._allocate(1)
        self._needs_reset = True
        self._act_shape = (s.n_act,)
        self._scenario_name = s.cfg["scenario"]
        self._ic: InitialCondition | None = None
        self._renderer: Renderer | None = None
        self._minimal = s.cfg["info"] == "minimal"
        self._prng: np.random.Generator | None = None  # perturbation draws (if any)
        self._perturbation: dict = {}
        self._pinfo = s.episodes.new_records(1)  # the episode's draws (EpisodeDraws)

    _SINGLE = True

    def _bind(self) -> None:
        super()._bind()
        self._A0, self._G0, self._TERMS0 = self._A[0], self._G[0], self._TERMS[0]

    @property
    def episode(self) -> EpisodeStatus:
        """Time, steps, step limit and initial condition of the current episode."""
        ep = self._EP[0]
        return EpisodeStatus(float(ep[EP.T]), int(ep[EP.STEPS]), self._setup.max_steps, self._ic)

    # --------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[np.ndarray, dict]:
        # options are checked before anything changes, and a reset that fails anyway (no
        # valid draw, a state outside the envelope) leaves the env exactly as it was
        s = self._setup
        options = reset_options(
            options, ("scenario", "state", "curriculum"), self.variant, s.equilibrium
        )
        if "state" in options:
            options["state"] = s.initial_condition_from(options["state"])
        snap = self._snapshot()
        try:
            return self._reset(seed, options)
        except BaseException:
            self._restore(snap)
            raise

    def _reset(self, seed: int | None, options: dict) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        s = self._setup
        if "scenario" in options:
            self._scenario_name, self._sampler = options["scenario"]
        if "curriculum" in options:
            self._curriculum = options["curriculum"]
        if s.perturbed:
            if seed is not None or self._prng is None:
                self._prng = pert.generator(seed)
            self._draw_aircraft()
        if "state" in options:
            ic = options["state"]
            code = self._start(ic)
            if code != END.RUNNING:
                raise ValueError(
                    "options['state'] starts outside the valid envelope or limits: "
                    f"{END_NAMES[code]}"
                )
        else:
            ic = self._draw_start()
        self._needs_reset = False
        if self._minimal:
            return self._OBS[0].copy(), {}
        info = self._info(END.RUNNING)
        info["scenario"] = ic.scenario
        info["initial_condition"] = ic.as_dict()
        if s.perturbed:
            info["perturbation"] = self._perturbation
        return self._OBS[0].copy(), info

    def _draw_aircraft(self) -> None:
        """This episode's perturbation draws (parameters, tables, model, key, biases)."""
        assert self._prng is not None  # set by _reset whenever the env is perturbed
        self._setup.episodes.draw([self._prng], self._row0, self._pinfo, self._PAR, self._TAB)

    def _draw_start(self) -> InitialCondition:
        """Draw initial conditions until one is valid and start from it (see MAX_DRAWS)."""
        tries = 0
        while True:
            ic = self._sampler.sample(self.np_random, self._curriculum)
            if self._start(ic) == END.RUNNING:
                return ic
            tries += 1
            if tries >= MAX_DRAWS:
                raise RuntimeError(
                    f"scenario {self._scenario_name!r}: no valid draw in {MAX_DRAWS}"
                )
            if self._setup.perturbed and tries % STATE_DRAWS_PER_PERTURBATION == 0:
                self._draw_aircraft()  # this aircraft cannot fly it: another one

    def _start(self, ic: InitialCondition) -> int:
        s = self._setup
        x, u, a = s.build(ic, self._PAR[0]) if s.perturbed else s.build(ic)
        self._X[0] = x
        self._U[0] = u
        self._A_prev[0] = a
        if s.perturbed:  # the wind, the perturbation row, the episode's info
            s.episodes.start(
                self._row0, (ic.altitude_m,), self._pinfo, self._X, self._PAR, self._PT
            )
            self._perturbation = s.episodes.info(self._pinfo[0])
        self._ic = ic
        self._TERMS[:] = 0.0
        self._observe(self._row0, self._code0)
        return int(self._code0[0])

    def step(
        self, action: np.ndarray | Sequence[float]
    ) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (the episode has ended or not started)")
        shape = np.shape(action)
        if shape != self._act_shape:
            raise ValueError(f"action must have shape {self._act_shape}, got {shape}")
        self._A0[:] = action  # converted in place (no float64 copy of the action per step)
        # the kernel checks finiteness and clips before it changes anything
        if core.env_step(*self._step_args) < 0:
            raise ValueError(f"action must be finite, got {action}")
        code = int(self._CODE[0])
        terminated = code != _RUNNING and code != _TIME_LIMIT
        truncated = code == _TIME_LIMIT
        info = {} if self._minimal else self._info(code)
        if terminated or truncated:
            self._needs_reset = True
            info["episode_metrics"] = episode_metrics(
                self._EP[0], self._G[0], code, self._setup.n_act
            )
        if self.render_mode == "human":
            self.render()
        return self._OBS[0].copy(), float(self._REW[0]), terminated, truncated, info

    def step_past_end(self, action: np.ndarray | Sequence[float]) -> tuple[np.ndarray, int]:
        """One compiled step with ``action`` from the current state, also after the episode
        has ended (no reset, no info, no render): ``(observation, outcome code)``, the code an
        :class:`~gtm_gym.envs.layout.END` value. For tools that fly a planned action sequence
        on to its end, past the env's termination (the oracle's warm starts); a training loop
        wants :meth:`step`. ``ValueError`` for an action of the wrong shape or not finite."""
        shape = np.shape(action)
        if shape != self._act_shape:
            raise ValueError(f"action must have shape {self._act_shape}, got {shape}")
        self._A0[:] = action
        if core.env_step(*self._step_args) < 0:
            raise ValueError(f"action must be finite, got {action}")
        return self._OBS[0].copy(), int(self._CODE[0])

    def episode_model(self) -> tuple[FullModel | LongitudinalModel, float]:
        """``(model, success_speed_mps)``: the dynamics model this episode's aircraft flies
        (a :class:`~gtm_gym.dynamics.FullModel` or
        :class:`~gtm_gym.dynamics.LongitudinalModel`; under ``randomize=`` or a list of
        ``aero=`` models, the drawn model with the drawn parameters and aero scale factors
        applied) and the airspeed its success test asks for. Wind, turbulence and sensor
        noise are not part of it. For tools that model the episode outside the env (the
        recovery oracle); call after :meth:`reset`."""
        if self._ic is None:
            raise RuntimeError("call reset() before episode_model()")
        s = self._setup
        if not s.perturbed:
            return s.model, float(s.cfg_array[CF.S_SPEED])
        return s.episodes.episode_model(self._pinfo[0]), float(self._PT[0, core.PT.SPEED_MIN])

    def _info(self, code: int) -> dict:
        # G_NAMES / TERM_NAMES have the arrays' lengths by construction (checked at import)
        return {
            "termination_reason": END_NAMES[code],
            "time_s": self._EP.item(0, EP.T),
            "flight": dict(zip(G_NAMES, self._G0.tolist())),  # noqa: B905
            "reward_terms": dict(zip(TERM_NAMES, self._TERMS0.tolist())),  # noqa: B905
        }

    # -------------------------------------------------------------- state I/O
    def get_state(self) -> dict:
        """Everything needed to continue this episode exactly (a deep copy): the aircraft,
        the perturbation state (turbulence filters, noise generator, drawn parameters)."""
        state = {key: getattr(self, f"_{key}").copy() for key in self._STATE_KEYS}
        state.update(
            {
                "rng": self.np_random.bit_generator.state,
                "needs_reset": self._needs_reset,
                "scenario": self._scenario_name,
                "curriculum": self._curriculum,
                "prng": None if self._prng is None else self._prng.bit_generator.state,
                "perturbation": copy.deepcopy(self._perturbation),
            }
        )
        return state

    def set_state(self, state: dict) -> None:
        """Restore a state from :meth:`get_state`; the continuation is bit-identical.

        Everything is checked before anything is written: a bad state raises ``ValueError``
        and leaves the env as it was.
        """
        keys = (
            *self._STATE_KEYS,
            "rng",
            "needs_reset",
            "scenario",
            "curriculum",
            "prng",
            "perturbation",
        )
        if not isinstance(state, dict):
            raise ValueError(f"set_state: expected a dict from get_state(), got {type(state)}")
        missing = [k for k in keys if k not in state]
        if missing:
            raise ValueError(f"set_state: missing keys {missing}")
        arrays = {}
        for key in self._STATE_KEYS:
            arr = getattr(self, f"_{key}")
            try:
                value = np.array(state[key], dtype=arr.dtype)
            except (TypeError, ValueError) as e:
                raise ValueError(f"set_state: {key} is not a numeric array: {e}") from e
            if value.shape != arr.shape:
                raise ValueError(f"set_state: {key} has shape {value.shape}, expected {arr.shape}")
            # non-finite values are kept: the next step ends the episode as non_finite
            arrays[key] = value
        name = check_scenario(state["scenario"])
        sampler = (
            self._sampler
            if name == self._scenario_name
            else Sampler(name, self.variant, self._setup.equilibrium)
        )
        curriculum = check_curriculum(state["curriculum"])
        if not isinstance(state["needs_reset"], (bool, np.bool_)):
            raise ValueError(f"set_state: needs_reset must be a bool, got {state['needs_reset']!r}")
        rng = _generator("rng", state["rng"])
        prng = None if state["prng"] is None else _generator("prng", state["prng"])
        if not isinstance(state["perturbation"], dict):
            raise ValueError("set_state: perturbation must be a dict (from get_state())")
        # all checked: write
        for key, value in arrays.items():
            getattr(self, f"_{key}")[...] = value
        self._sampler, self._scenario_name, self._curriculum = sampler, name, curriculum
        self.np_random.bit_generator.state = rng.bit_generator.state
        self._needs_reset = bool(state["needs_reset"])
        self._prng = prng
        self._perturbation = copy.deepcopy(state["perturbation"])

    # -------------------------------------------------------------- rendering
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        if self._renderer is None:
            from gtm_gym.envs.render import Renderer

            self._renderer = Renderer(self.render_mode, self.variant)
        return self._renderer.render(self._G[0], self._EP[0])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _generator(key: str, state: Any) -> np.random.Generator:
    """A generator in the bit-generator ``state`` of ``set_state``'s entry ``key``."""
    g = np.random.default_rng()
    try:
        g.bit_generator.state = state
    except (TypeError, ValueError, KeyError) as e:
        raise ValueError(f"set_state: {key} is not a generator state: {e}") from e
    return g


class GTMStallRecoveryLongitudinalEnv(GTMStallRecoveryEnv):
    __doc__ = ENV_DOC
    variant = "longitudinal"
