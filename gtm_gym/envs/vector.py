"""The vector envs of GTMStallRecovery-v0 and GTMStallRecoveryLongitudinal-v0: N aircraft
stepped in one compiled call (``gym.make_vec``)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from gtm_gym.envs import config as config_mod
from gtm_gym.envs import core, threads
from gtm_gym.envs import perturbation as pert
from gtm_gym.envs.layout import END, END_NAMES, EP, G_NAMES, TERM_NAMES
from gtm_gym.envs.packed import PackedState
from gtm_gym.envs.scenarios import InitialCondition, Sampler
from gtm_gym.envs.setup import (
    MAX_DRAWS,
    STATE_DRAWS_PER_PERTURBATION,
    Setup,
    episode_metrics,
    reset_options,
)
from gtm_gym.envs.views import EpisodeStatus, read_only

_RUNNING = int(END.RUNNING)
PARALLEL_MIN_ENVS = 256


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    """An AutoresetMode from the enum, its value ("NextStep") or its name ("next_step")."""
    if isinstance(mode, AutoresetMode):
        return mode
    if isinstance(mode, str):
        key = mode.replace("-", "_").replace(" ", "_").lower()
        for m in AutoresetMode:
            if key in (m.name.lower(), m.value.lower()):
                return m
    allowed = ", ".join(f"{m.name} ({m.value!r})" for m in AutoresetMode)
    raise config_mod.ConfigError(f"autoreset_mode must be one of {allowed}, got {mode!r}")


def _reset_mask(mask: Any, n: int) -> np.ndarray | None:
    """``options["reset_mask"]`` checked as Gymnasium's SyncVectorEnv checks it."""
    if mask is None:
        return None
    if not isinstance(mask, np.ndarray):
        raise TypeError(f"options['reset_mask'] must be a numpy array, got {type(mask)}")
    if mask.shape != (n,):
        raise ValueError(f"options['reset_mask'] must have shape ({n},), got {mask.shape}")
    if mask.dtype != np.bool_:
        raise TypeError(f"options['reset_mask'] must have dtype bool, got {mask.dtype}")
    if not mask.any():
        raise ValueError("options['reset_mask'] must have at least one True value")
    return mask


class GTMStallRecoveryVectorEnv(PackedState, gym.vector.VectorEnv):
    """N aircraft stepped in one compiled call; see :class:`GTMStallRecoveryEnv`.

    ``autoreset_mode`` (a ``gymnasium.vector.AutoresetMode`` or its name/value, e.g.
    ``"next_step"``, ``"SameStep"``), as Gymnasium 1.x defines the modes; in
    ``self.autoreset_mode`` and ``metadata["autoreset_mode"]``:

    * ``NEXT_STEP`` (default, Gymnasium's): the step where env i ends returns its last
      observation, with ``episode_metrics``, ``flight`` (keyed by ``G_NAMES``) and
      ``commands`` in ``infos`` (masks ``_episode_metrics``, ``_flight``, ``_commands``). The
      next ``step`` resets env i instead of stepping it (its action is ignored): first
      observation of the new episode, reward 0, terminated and truncated False.
    * ``SAME_STEP``: the step where env i ends already returns the next episode's first
      observation; the last one is in ``infos["final_obs"][i]``, its info in
      ``infos["final_info"]`` (``episode_metrics``, ``flight``, ``commands`` with their
      masks), masks ``_final_obs``, ``_final_info``.
    * ``DISABLED``: as NEXT_STEP at the end, but nothing resets by itself: call
      ``reset(options={"reset_mask": mask})``; stepping an ended env raises RuntimeError.

    ``reset(options={"reset_mask": mask})`` (bool array of shape (num_envs,)) resets only
    the masked envs in any mode. New episodes are drawn from env i's own generator, so env i
    reset with seed s equals a single env reset with seed s + i in every mode.

    ``parallel``: step the aircraft on numba's threads (bit-identical results). Default:
    from ``PARALLEL_MIN_ENVS`` aircraft on a multi-core machine; pass ``False`` when a
    learner shares the cores (it measured 2.4 times slower there, before idle threads
    slept), ``True`` to force it. The threads wait passively between steps
    (:mod:`gtm_gym.envs.threads`: no core spins while Python resets aircraft; set
    ``OMP_WAIT_POLICY`` or ``GOMP_SPINCOUNT`` yourself to choose otherwise). Other keyword
    arguments are the single env's.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
    variant = "full"

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        config: str | os.PathLike | Mapping | None = None,
        parallel: bool | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ) -> None:
        if not config_mod.is_integer(num_envs) or num_envs < 1:
            raise config_mod.ConfigError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        num_envs = int(num_envs)
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.metadata = dict(type(self).metadata, autoreset_mode=self.autoreset_mode)
        if kwargs.get("render_mode") is not None:
            raise ValueError("the vector env does not render; use a single env or RerunRecorder")
        if max_episode_steps is not None:
            agent_hz = kwargs.get("agent_hz", config_mod.DEFAULTS["agent_hz"])
            kwargs["max_episode_seconds"] = max_episode_steps / agent_hz
        self._setup = s = Setup(self.variant, config, kwargs)
        self.config = s.cfg
        self.num_envs = n = num_envs
        self.single_action_space = s.action_space
        self.single_observation_space = s.observation_space
        self.action_space = batch_space(s.action_space, n)
        self.observation_space = batch_space(s.observation_space, n)
        self.observation_names = s.obs_names
        self.render_mode = None
        self._allocate(n)  # with a scratch row per aircraft for the threads
        self._rngs = [seeding.np_random(None)[0] for _ in range(n)]
        self._prngs = [pert.generator(None) for _ in range(n)] if s.perturbed else []
        self._pinfo = s.episodes.new_records(n)  # the episodes' draws (EpisodeDraws)
        self._ics: list[InitialCondition | None] = [None] * n  # current episodes' draws
        self._sampler = Sampler(s.cfg["scenario"], self.variant, s.equilibrium)
        self._curriculum = s.cfg["curriculum"]
        self._end_names = np.array(END_NAMES)
        self._started = False
        # envs that ended at the last step (NEXT_STEP resets them at the next one)
        self._ended = np.zeros(n, dtype=bool)
        self._any_ended = False
        self._minimal = s.cfg["info"] == "minimal"
        # threads: bit-identical results either way; they pay off for large batches on an
        # otherwise idle machine, and hurt next to a learner on the same cores
        if parallel is None:
            parallel = n >= PARALLEL_MIN_ENVS and (os.cpu_count() or 1) > 1
        if parallel:  # idle workers sleep instead of spinning between steps (envs.threads)
            threads.start_thread_pool()
        self._step_fn = core.env_step_parallel if parallel else core.env_step

    @property
    def ended(self) -> np.ndarray:
        """Per env, read-only: did its episode end on the last step? With NEXT_STEP autoreset
        the next ``step`` resets those envs (and ignores their actions)."""
        return read_only(self._ended)

    @property
    def episode(self) -> EpisodeStatus:
        """Per env: time (read-only view), steps, and initial conditions; the step limit."""
        return EpisodeStatus(
            read_only(self._EP[:, EP.T]),
            self._EP[:, EP.STEPS].astype(np.int64),
            self._setup.max_steps,
            tuple(self._ics),
        )

    def _reset_rows(self, rows: npt.ArrayLike) -> None:
        """New episodes for envs ``rows``, each drawn from its own generator (redrawn until
        valid, as the single env does) and observed in one compiled call per round."""
        s = self._setup
        pending = np.asarray(rows, dtype=np.int64)
        ep, perturbed = s.episodes, s.perturbed
        if perturbed:  # the aircraft: one batched call (EpisodeDraws)
            ep.draw(self._prngs, pending, self._pinfo, self._PAR, self._TAB)
        failed = dict.fromkeys(pending.tolist(), 0)
        for _ in range(MAX_DRAWS):
            ics = []
            for i in pending.tolist():
                ic = self._sampler.sample(self._rngs[i], self._curriculum)
                x, u, a = s.build(ic, self._PAR[i]) if perturbed else s.build(ic)
                self._X[i] = x
                self._U[i] = u
                self._A_prev[i] = a
                ics.append(ic)
            if perturbed:  # wind, perturbation rows, turbulence at the start altitudes
                ep.start(
                    pending,
                    [ic.altitude_m for ic in ics],
                    self._pinfo,
                    self._X,
                    self._PAR,
                    self._PT,
                )
            codes = np.empty(pending.size, dtype=np.int64)
            self._observe(pending, codes)
            for i, ic, code in zip(pending.tolist(), ics, codes.tolist(), strict=True):
                if code == _RUNNING:
                    self._ics[i] = ic
            pending = pending[codes != _RUNNING]
            if not pending.size:
                return
            if perturbed:  # as the single env: a new aircraft after every 100 failed states
                redraw = []
                for i in pending.tolist():
                    failed[i] += 1
                    if failed[i] % STATE_DRAWS_PER_PERTURBATION == 0:
                        redraw.append(i)
                if redraw:
                    ep.draw(self._prngs, redraw, self._pinfo, self._PAR, self._TAB)
        raise RuntimeError(f"no valid draw in {MAX_DRAWS}")

    def _drawn(self, rows: npt.ArrayLike) -> dict:
        """info["perturbation"] of the episodes of ``rows`` (per-aircraft arrays)."""
        return self._setup.episodes.stacked_info(self._pinfo, rows, self.num_envs)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict | None = None
    ) -> tuple[np.ndarray, dict]:
        """Reset every env, or with ``options={"reset_mask": mask}`` only the masked ones.

        ``seed``: an int s seeds env i with s + i; a list gives one seed (or None) per env.
        """
        options = reset_options(
            options, ("scenario", "curriculum", "reset_mask"), self.variant, self._setup.equilibrium
        )
        mask = _reset_mask(options.pop("reset_mask", None), self.num_envs)
        seeds: list | None = None
        if seed is not None:
            if not isinstance(seed, (list, tuple)) and not config_mod.is_integer(seed):
                raise ValueError(f"seed must be an integer >= 0 or a list of them, got {seed!r}")
            seeds = (
                list(seed)
                if isinstance(seed, (list, tuple))
                else [int(seed) + i for i in range(self.num_envs)]
            )
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed list must have {self.num_envs} entries")
            bad = [
                sd for sd in seeds if sd is not None and not (config_mod.is_integer(sd) and sd >= 0)
            ]
            if bad:
                raise ValueError(f"seeds must be integers >= 0 (or None), got {bad[0]!r}")
        curriculum = options.get("curriculum", self._curriculum)
        sampler = options["scenario"][1] if "scenario" in options else self._sampler
        # everything validated: change state from here on; a reset that fails anyway (no
        # valid draw) leaves every env as it was
        snap = self._snapshot()
        try:
            return self._reset(seeds, mask, sampler, curriculum)
        except BaseException:
            self._restore(snap)
            raise

    def _reset(
        self, seeds: list | None, mask: np.ndarray | None, sampler: Sampler, curriculum: float
    ) -> tuple[np.ndarray, dict]:
        first = seeds[0] if seeds else None
        super().reset(seed=first if isinstance(first, int) else None)
        rows = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        if seeds is not None:
            for i in rows.tolist():
                if seeds[i] is not None:
                    self._rngs[i] = seeding.np_random(int(seeds[i]))[0]
                    if self._setup.perturbed:
                        self._prngs[i] = pert.generator(int(seeds[i]))
        self._sampler, self._curriculum = sampler, curriculum
        self._TERMS[rows] = 0.0
        self._reset_rows(rows)
        self._ended[rows] = False
        self._any_ended = bool(self._ended.any())
        self._started = True
        infos: dict = {}
        if self._setup.perturbed:
            infos["perturbation"] = self._drawn(rows)
            infos["_perturbation"] = np.zeros(self.num_envs, dtype=bool)
            infos["_perturbation"][rows] = True
        return self._OBS.copy(), infos

    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        if not self._started:
            raise RuntimeError("call reset() before step()")
        s = self._setup
        shape = np.shape(actions)
        if shape != (self.num_envs, s.n_act):
            raise ValueError(f"actions must have shape ({self.num_envs}, {s.n_act}), got {shape}")
        mode = self.autoreset_mode
        self._A[...] = actions  # converted in place, as in the single env
        restart = None
        if self._any_ended:
            if mode is AutoresetMode.DISABLED:
                raise RuntimeError(
                    f"envs {np.flatnonzero(self._ended).tolist()} have ended and autoreset_mode "
                    "is DISABLED: reset them with reset(options={'reset_mask': mask})"
                )
            if not np.isfinite(self._A).all():  # before the resets below change anything
                raise ValueError("actions must be finite")
            # NEXT_STEP: the envs that ended last step start a new episode instead of stepping
            restart = np.flatnonzero(self._ended)
            self._reset_rows(restart)
            # (with the perturbation state: turbulence, noise generator, observation ring)
            held = (
                self._X,
                self._U,
                self._A_prev,
                self._EP,
                self._G,
                self._OBS,
                self._PT,
                self._HIST,
            )
            kept = [a[restart] for a in held]
        if self._step_fn(*self._step_args) < 0:
            raise ValueError("actions must be finite")
        if restart is not None:
            for a, k in zip(held, kept, strict=True):
                a[restart] = k
            self._REW[restart] = 0.0
            self._TERMS[restart] = 0.0
            self._CODE[restart] = _RUNNING
        code = self._CODE
        terminated = (code != END.RUNNING) & (code != END.TIME_LIMIT)
        truncated = code == END.TIME_LIMIT
        infos: dict = (
            {}
            if self._minimal
            else {
                "termination_reason": self._end_names[code],
                # one copy, columns as views (not one array per term)
                "reward_terms": dict(zip(TERM_NAMES, self._TERMS.copy().T, strict=True)),
            }
        )
        ended = terminated | truncated
        done = np.flatnonzero(ended)
        if restart is not None and s.perturbed:  # the draws of the episodes started here
            infos["perturbation"] = self._drawn(restart)
            infos["_perturbation"] = np.zeros(self.num_envs, dtype=bool)
            infos["_perturbation"][restart] = True
        if done.size:
            last = self._final_info(done, ended)
            if mode is AutoresetMode.SAME_STEP:
                infos["final_obs"] = self._OBS.copy()
                infos["_final_obs"] = ended
                infos["final_info"] = last
                infos["_final_info"] = ended.copy()
                self._reset_rows(done)
                if s.perturbed:  # the new episodes' draws
                    infos["perturbation"] = self._drawn(done)
                    infos["_perturbation"] = ended.copy()
            else:
                infos.update(last)
        if mode is not AutoresetMode.SAME_STEP:
            self._ended = ended.copy()
            self._any_ended = bool(done.size)
        return self._OBS.copy(), self._REW.copy(), terminated, truncated, infos

    def _final_info(self, done: np.ndarray, ended: np.ndarray) -> dict:
        """The info of the envs ``done`` at their last step (the single env's, batched)."""
        s = self._setup
        code = self._CODE
        metrics = [episode_metrics(self._EP[i], self._G[i], int(code[i]), s.n_act) for i in done]
        out: dict = {"episode_metrics": {}}
        for key in metrics[0]:
            col = np.zeros(self.num_envs, dtype=object)
            for i, m in zip(done, metrics, strict=True):
                col[i] = m[key]
            out["episode_metrics"][key] = col
        out["_episode_metrics"] = ended.copy()
        if self._minimal:
            return out
        # the flight quantities and commands of the last step, before a reset overwrites
        # them (info["flight"] of the single env; commands after the action map)
        out["flight"] = dict(zip(G_NAMES, self._G.copy().T, strict=True))
        out["_flight"] = ended.copy()
        out["commands"] = self._U.copy()
        out["_commands"] = ended.copy()
        return out

    def close_extras(self, **kwargs: Any) -> None:
        pass


class GTMStallRecoveryLongitudinalVectorEnv(GTMStallRecoveryVectorEnv):
    __doc__ = GTMStallRecoveryVectorEnv.__doc__
    variant = "longitudinal"
