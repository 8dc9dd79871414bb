"""Evaluate a policy (a training run, a model.zip or the classical baseline) on fixed upsets.

    gtm-eval --policy runs/longitudinal_ppo-20260101-120000 \\
             --suite configs/benchmarks/longitudinal.yaml --out results/

Every episode is reset with its own seed, so a (policy, suite) pair gives the same numbers
every time. Observation normalisation saved beside the model (``vecnormalize.pkl``) is
applied with ``training=False``. Prints per scenario: success rate, altitude loss (mean,
95th percentile), time to recover, peak load factor, failures by reason; writes
``results.json``, ``results.md`` and PNG plots (trajectories, a recoverability map).
"""

from __future__ import annotations

import argparse
import collections
import copy
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from gymnasium.envs.registration import load_env_creator

import gtm_gym  # noqa: F401  (registers the environments)
from gtm_gym import write_atomic
from gtm_gym.envs.layout import VARIANT_NAMES, G
from gtm_gym.policies import (  # noqa: F401  (public here too, for the tools and users)
    ALGOS,
    ObsNormalizer,
    PolicyLoadError,
    load_model,
    load_policy,
    load_vecnormalize,
    observation_kwargs,
    policy_sha256,
)

from .stats import bootstrap_ci, wilson_interval

EXIT_BAD_MODEL = 2
BOOTSTRAP_SEED = 0  # the altitude-loss interval's resampling: same results, same interval
#: The actions of each variant (by action-vector length), in order (the env's docstring).
ACTION_NAMES = {2: ["elevator", "throttle"], 4: ["aileron", "elevator", "rudder", "throttle"]}


# --------------------------------------------------------------------------- file helpers
def atomic_write(path: str | os.PathLike, write: Callable[[Any], None], mode: str = "w") -> None:
    """Write ``path`` through ``write(fileobj)`` (text unless ``"b"`` in ``mode``), atomically.

    The old name of :func:`gtm_gym.write_atomic` for these tools (synced to disk).
    """
    write_atomic(path, write, text="b" not in mode)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """:func:`gtm_gym.write_atomic` of a text (UTF-8, synced to disk)."""
    write_atomic(path, text)


def variant_of(env_id: str) -> str:
    """The variant an env id runs (``"full"`` or ``"longitudinal"``), read from the class its
    registration builds (not guessed from the id); :class:`EnvArgumentError` for an id that
    is not a gtm_gym env."""
    if not isinstance(env_id, str) or env_id not in gym.registry:
        raise EnvArgumentError(f"unknown env id {env_id!r}")
    entry = gym.spec(env_id).entry_point
    creator = load_env_creator(entry) if isinstance(entry, str) else entry
    variant = getattr(creator, "variant", None)
    if variant not in VARIANT_NAMES:
        raise EnvArgumentError(
            f"env id {env_id!r} is not a gtm_gym env (its class has no variant in {VARIANT_NAMES})"
        )
    return str(variant)


# --------------------------------------------------------------------------- env arguments
class EnvArgumentError(ValueError):
    """A bad ``--env-kwargs`` item, env id or env argument (one line, exit 2)."""


def parse_env_kwargs(items: Sequence[str] | None) -> dict:
    """``KEY=VALUE`` items -> a dict; each value is parsed as YAML (scalars, lists,
    mappings: ``aero=cunis2019``, ``success={hold_s: 2}``). Dotted keys set a nested key
    (``failure.nz_max=3``)."""
    out: dict = {}
    for item in items or ():
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise EnvArgumentError(f"--env-kwargs expects KEY=VALUE, got {item!r}")
        try:
            value = yaml.safe_load(raw) if raw.strip() else None
        except yaml.YAMLError as e:
            first = str(e).splitlines()[0]
            raise EnvArgumentError(f"--env-kwargs {item!r}: value is not YAML ({first})") from e
        node = out
        parts = key.strip().split(".")
        for part in parts[:-1]:
            if not isinstance(node.get(part), dict):
                node[part] = {}
            node = node[part]
        node[parts[-1]] = value
    return out


def merge_env_kwargs(base: dict | None, over: dict) -> dict:
    """``base`` updated by ``over``; nested mappings (``success``, ``failure``) merged."""
    out = copy.deepcopy(dict(base or {}))
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge_env_kwargs(out[k], v)
        else:
            out[k] = v
    return out


def check_env(env_id: object, env_kwargs: dict | None, scenarios: Iterable[str] = ()) -> None:
    """Build the env once (and each scenario's draw) so a bad id, argument or scenario is
    found before any episode runs; raises :class:`EnvArgumentError` with one line."""
    if not isinstance(env_id, str) or env_id not in gym.registry:
        ids = ", ".join(k for k in gym.registry if k.startswith("GTM"))
        raise EnvArgumentError(f"unknown env id {env_id!r}; available: {ids}")
    kwargs = dict(env_kwargs or {})
    for sc in [None, *scenarios]:
        try:
            env = gym.make(env_id, **(kwargs if sc is None else {**kwargs, "scenario": sc}))
            env.reset(seed=0)
            env.close()
        except (ValueError, TypeError, OSError, RuntimeError) as e:
            where = "env_kwargs" if sc is None else f"scenario {sc!r}"
            raise EnvArgumentError(f"{where}: {' '.join(str(e).split())}") from e


# --------------------------------------------------------------------------- policies
def with_policy_observation(policy, env_kwargs: dict | None) -> dict:
    """``env_kwargs`` with the observation-shaping arguments of the run that trained
    ``policy`` (:func:`gtm_gym.policies.observation_kwargs`: ``observation``,
    ``observation_history``) where they are not given; a different value given is refused
    (the policy would see observations of another meaning)."""
    out = dict(env_kwargs or {})
    if not isinstance(policy, (str, os.PathLike)) or str(policy) == "baseline":
        return out
    path = Path(policy)
    if _is_rllib_run(path) or not (path.is_dir() or path.is_file()):
        return out
    try:
        trained = observation_kwargs(path)
    except PolicyLoadError:
        return out  # load_policy says what is wrong with the files
    for key, value in trained.items():
        if key in out and out[key] != value:
            raise ValueError(
                f"env_kwargs: {key}={out[key]!r}, but the policy {policy} was trained with "
                f"{key}={value!r} (its config.yaml); leave {key} out or give {value!r}"
            )
        out[key] = value
    return out


def resolve_policy(policy, env_id: str, env_kwargs: dict | None = None, normalize: bool = True):
    """``(predict, normalizer, description)`` for a run dir, a model.zip, "baseline" or a model.

    ``predict(obs_batch) -> actions`` is deterministic; trained models are loaded by
    :func:`gtm_gym.policies.load_policy` (with the normalisation saved beside them, which
    is required unless ``normalize`` is false) and checked against the env's observation
    and action shapes (a policy of the other variant is a :class:`PolicyLoadError`).
    """
    if isinstance(policy, str) and policy == "baseline":
        from .baseline import BaselinePolicy

        env = gym.make(env_id, **(env_kwargs or {}))
        names, variant = env.unwrapped.observation_names, env.unwrapped.variant
        env.close()
        bp = BaselinePolicy(names, variant)
        return (lambda o: bp.predict(o, deterministic=True)[0]), None, "baseline"
    if hasattr(policy, "predict"):
        return (lambda o: policy.predict(o, deterministic=True)[0]), None, type(policy).__name__
    path = Path(policy)
    if _is_rllib_run(path):
        # a gtm-train --engine rllib run (needs gtm-gym[rllib])
        from .rllib_policy import load_checkpoint_policy

        return load_checkpoint_policy(path / "checkpoint"), None, str(path)
    env = gym.make(env_id, **(env_kwargs or {}))
    obs_shape, act_shape = env.observation_space.shape, env.action_space.shape
    env.close()
    loaded = load_policy(
        policy, normalize=normalize, observation_shape=obs_shape, action_shape=act_shape
    )
    return loaded.predict, loaded.normalizer, loaded.description


def _is_rllib_run(path: Path) -> bool:
    """A ``gtm-train --engine rllib`` run folder (its policy is an RLlib checkpoint)."""
    return path.is_dir() and (path / "checkpoint" / "rllib_checkpoint.json").is_file()


def policy_fingerprint(policy, normalize: bool = True) -> str | None:
    """What a results file records as the policy it flew: "baseline", the sha256 of a
    model's files (:func:`gtm_gym.policies.policy_sha256`), or None for an in-memory model
    or an RLlib checkpoint (not fingerprinted)."""
    if isinstance(policy, str) and policy == "baseline":
        return "baseline"
    if not isinstance(policy, (str, os.PathLike)):
        return None
    path = Path(policy)
    if _is_rllib_run(path):
        return None
    try:
        return policy_sha256(path, normalize=normalize)
    except (OSError, PolicyLoadError):
        return None


# --------------------------------------------------------------------------- rollouts
class ElevatorActivity:
    """How smoothly a policy flies the elevator: the actual deflection, once per agent step.

    ``elevator_rate_mean_dps``: mean |d eta / dt| over the episode (deg/s).
    ``elevator_reversals_per_s``: sign changes of the deflection's motion per second, motion
    below ``dead_band_deg`` per step not counted (0.05 deg per 50 ms step = 1 deg/s: slower
    drift is not a reversal). A bang-bang elevator limit cycle shows as several per second.
    """

    def __init__(self, eta_rad: float, dt_s: float, dead_band_deg: float = 0.05) -> None:
        self.last = eta_rad
        self.dt = dt_s
        self.band = math.radians(dead_band_deg)
        self.travel = 0.0
        self.steps = 0
        self.reversals = 0
        self.sign = 0

    def add(self, eta_rad: float) -> None:
        d = eta_rad - self.last
        self.last = eta_rad
        self.travel += abs(d)
        self.steps += 1
        if abs(d) > self.band:
            sign = 1 if d > 0 else -1
            if self.sign and sign != self.sign:
                self.reversals += 1
            self.sign = sign

    def metrics(self) -> dict:
        t = max(self.steps * self.dt, 1e-9)
        return {
            "elevator_rate_mean_dps": math.degrees(self.travel) / t,
            "elevator_reversals_per_s": self.reversals / t,
        }


def recording_label(scenario: str | None) -> str:
    """The file-name part of a scenario's recordings: its name, or for a scenario given as a
    YAML path its file stem (``configs/scenarios/x.yaml`` -> ``x``, not nested folders)."""
    if scenario is None:
        return "default"
    if scenario.endswith((".yaml", ".yml")) or "/" in scenario or "\\" in scenario:
        return Path(scenario).stem
    return scenario


def run_episodes(  # noqa: C901 (one lockstep loop over the episodes, its options inline)
    predict: Callable[[np.ndarray], np.ndarray],
    env_id: str,
    scenario: str | None,
    seeds: Sequence[int],
    env_kwargs: dict | None = None,
    normalizer: Callable[[np.ndarray], np.ndarray] | None = None,
    states: Sequence[dict] | None = None,
    record: bool = False,
    rerun_dir: str | os.PathLike | None = None,
    n_rerun: int = 1,
) -> list[dict]:
    """One episode per seed (or per initial ``states`` entry), policies batched in lockstep.

    Returns the env's ``episode_metrics`` per episode plus ``seed``, ``scenario``,
    ``return``; with ``record`` also ``trajectory`` (time, altitude, alpha, V arrays).
    With ``rerun_dir`` the first ``n_rerun`` episodes are recorded there through
    :class:`gtm_gym.rerun.RerunRecorder` (``<scenario>_seed<seed>.rrd``; the recorder
    does not change trajectories); the files are listed in each result's ``rrd``.
    """
    kwargs = dict(env_kwargs or {})
    kwargs["info"] = "full"  # the rollouts read the per-step info (a minimal-info config too)
    if scenario is not None:
        kwargs["scenario"] = scenario
    n = len(seeds) if states is None else len(states)
    envs = [gym.make(env_id, **kwargs).unwrapped for _ in range(n)]
    rrd: dict[int, str] = {}
    if rerun_dir is not None and states is None:
        from gtm_gym.rerun import RerunRecorder

        Path(rerun_dir).mkdir(parents=True, exist_ok=True)
        for k in range(min(n_rerun, n)):
            rrd[k] = str(Path(rerun_dir) / f"{recording_label(scenario)}_seed{int(seeds[k])}.rrd")
            envs[k] = RerunRecorder(envs[k], rrd[k])
    results: list[dict | None] = [None] * n
    first = []
    active = []
    elevator = {}  # per episode: ElevatorActivity of the actual elevator deflection
    for k, env in enumerate(envs):
        seed = int(seeds[k]) if states is None else (int(seeds[k]) if seeds else 0)
        try:
            opts = {"state": states[k]} if states is not None else None
            obs, info = env.reset(seed=seed, options=opts)
        except ValueError as e:  # a grid state outside the valid envelope
            results[k] = {
                "recovered": False,
                "termination_reason": "invalid_start",
                "error": str(e),
                "seed": seed,
            }
            first.append(np.zeros(env.observation_space.shape, np.float32))
            continue
        first.append(obs)
        active.append(k)
        elevator[k] = ElevatorActivity(info["flight"]["eta_rad"], env.unwrapped.dt)
    obs = np.stack(first).astype(np.float32)
    returns = np.zeros(n)
    traj: dict[int, list] = {k: [] for k in active}

    def _rec(k, env):
        env = env.unwrapped
        f = env.flight  # the env's current flight quantities (SI units, read-only)
        traj[k].append((env.episode.time_s, f[G.ALT], math.degrees(f[G.ALPHA]), f[G.V]))

    if record:
        for k in active:
            _rec(k, envs[k])
    while active:
        x = obs[active]
        if normalizer is not None:
            x = normalizer(x)
        actions = np.asarray(predict(x), dtype=np.float64).reshape(len(active), -1)
        still = []
        for a, k in zip(actions, active, strict=True):
            o, r, term, trunc, info = envs[k].step(a)
            obs[k] = o
            returns[k] += r
            elevator[k].add(info["flight"]["eta_rad"])
            if record:
                _rec(k, envs[k])
            if term or trunc:
                m = dict(info["episode_metrics"])
                m.update(
                    seed=int(seeds[k]) if seeds else 0,
                    scenario=scenario,
                    **{"return": float(returns[k])},
                )
                m.update(elevator[k].metrics())
                if record:
                    t = np.asarray(traj[k])
                    m["trajectory"] = {
                        "t": t[:, 0],
                        "altitude_m": t[:, 1],
                        "alpha_deg": t[:, 2],
                        "V_mps": t[:, 3],
                    }
                if k in rrd:
                    m["rrd"] = rrd[k]
                results[k] = m
            else:
                still.append(k)
        active = still
    for env in envs:
        env.close()
    return results  # type: ignore[return-value]


def evaluate(
    policy,
    env_id: str,
    scenario: str,
    seeds: Iterable[int],
    env_kwargs: dict | None = None,
) -> list[dict]:
    """One ``episode_metrics`` dict per seed, deterministic.

    ``policy``: a run directory, a model.zip path, ``"baseline"`` or an object with
    ``predict``. Normalisation statistics beside the model are applied (training=False).
    """
    predict, norm, _ = resolve_policy(policy, env_id, env_kwargs)
    return run_episodes(predict, env_id, scenario, list(seeds), env_kwargs, norm)


# --------------------------------------------------------------------------- summaries
def summarize(results: list[dict]) -> dict:
    rec = np.array([bool(m["recovered"]) for m in results])
    alt = np.array([m.get("altitude_loss_m", np.nan) for m in results], dtype=float)
    ttr = np.array([m.get("time_to_recover_s", np.nan) for m in results], dtype=float)
    nz = np.array([m.get("nz_max", np.nan) for m in results], dtype=float)
    ret = np.array([m.get("return", np.nan) for m in results], dtype=float)
    elev_rate = np.array([m.get("elevator_rate_mean_dps", np.nan) for m in results], dtype=float)
    elev_rev = np.array([m.get("elevator_reversals_per_s", np.nan) for m in results], dtype=float)
    failures = collections.Counter(m["termination_reason"] for m in results if not m["recovered"])

    def _f(x):
        return None if x is None or not np.isfinite(x) else float(x)

    ci_alt = bootstrap_ci(alt, seed=BOOTSTRAP_SEED)
    return {
        "episodes": len(results),
        "success_rate": float(rec.mean()) if len(rec) else 0.0,
        # 95 % intervals: Wilson for the rate, seeded bootstrap for the mean loss
        "success_rate_ci95": list(wilson_interval(int(rec.sum()), len(rec))),
        "altitude_loss_mean_m": _f(np.nanmean(alt)) if np.isfinite(alt).any() else None,
        "altitude_loss_mean_ci95_m": None if ci_alt is None else list(ci_alt),
        "altitude_loss_p95_m": _f(np.nanpercentile(alt, 95)) if np.isfinite(alt).any() else None,
        "time_to_recover_mean_s": (
            _f(np.nanmean(ttr[rec])) if rec.any() and np.isfinite(ttr[rec]).any() else None
        ),
        "peak_load_factor_g": _f(np.nanmax(nz)) if np.isfinite(nz).any() else None,
        "mean_return": _f(np.nanmean(ret)) if np.isfinite(ret).any() else None,
        "elevator_rate_mean_dps": _f(np.nanmean(elev_rate))
        if np.isfinite(elev_rate).any()
        else None,
        "elevator_reversals_per_s": _f(np.nanmean(elev_rev))
        if np.isfinite(elev_rev).any()
        else None,
        "failures": dict(failures),
    }


def _fmt(x, spec=".1f"):
    return "-" if x is None else format(x, spec)


def _ci(ci, spec=".0%") -> str:
    """``[lo, hi]`` of an interval (``spec`` per bound), empty for None."""
    if ci is None:
        return ""
    if spec == ".0%":
        return f"[{ci[0] * 100:.0f}, {ci[1] * 100:.0f}]"
    return f"[{format(ci[0], spec)}, {format(ci[1], spec)}]"


def markdown(policy_desc: str, suite: dict, summaries: dict[str, dict]) -> str:
    lines = [
        f"# Evaluation of `{policy_desc}`",
        "",
        f"env: `{suite['env_id']}`, env_kwargs: `{suite.get('env_kwargs') or {}}`",
        "",
        "95 % intervals in brackets: Wilson for success, seeded bootstrap for the mean "
        "altitude loss.",
        "",
        "| scenario | episodes | success [95 % CI] | alt loss mean [95 % CI] (m) "
        "| alt loss p95 (m) | time to recover (s) | peak nz (g) | elevator rate (deg/s) "
        "| elevator reversals (1/s) | failures |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, s in summaries.items():
        fails = ", ".join(f"{k}: {v}" for k, v in sorted(s["failures"].items())) or "-"
        lines.append(
            f"| {name} | {s['episodes']} | {s['success_rate']:.0%} {_ci(s['success_rate_ci95'])} "
            f"| {_fmt(s['altitude_loss_mean_m'])} {_ci(s['altitude_loss_mean_ci95_m'], '.1f')} "
            f"| {_fmt(s['altitude_loss_p95_m'])} "
            f"| {_fmt(s['time_to_recover_mean_s'], '.2f')} "
            f"| {_fmt(s['peak_load_factor_g'], '.2f')} | {_fmt(s['elevator_rate_mean_dps'])} "
            f"| {_fmt(s['elevator_reversals_per_s'], '.2f')} | {fails} |"
        )
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- plots
def _savefig(fig, path: Path) -> None:
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=100), "wb")


def plot_trajectories(runs: dict[str, list[dict]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for name, eps in runs.items():
        for j, m in enumerate(eps):
            tr = m.get("trajectory")
            if tr is None:
                continue
            style = "-" if m["recovered"] else "--"
            label = f"{name} seed {m['seed']}" if j < 3 else None
            for ax, key in zip(axes, ("altitude_m", "alpha_deg", "V_mps"), strict=True):
                ax.plot(tr["t"], tr[key], style, lw=1, label=label if ax is axes[0] else None)
    for ax, lab in zip(axes, ("altitude (m)", "alpha (deg)", "V (m/s)"), strict=True):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    axes[0].legend(fontsize=6, ncol=2)
    axes[0].set_title("trajectories (dashed: not recovered)")
    fig.tight_layout()
    _savefig(fig, path)
    plt.close(fig)


def recoverability_map(predict, normalizer, env_id, env_kwargs, n=8, V=30.0):
    """Success and altitude loss over initial alpha x pitch rate (wings level, gamma 0)."""
    alphas = np.linspace(5.0, 45.0, n)
    qs = np.linspace(-10.0, 30.0, n)
    states, idx = [], []
    for i, a in enumerate(alphas):
        for j, q in enumerate(qs):
            states.append(
                {
                    "V": V,
                    "alpha": math.radians(a),
                    "theta": math.radians(a),
                    "q": math.radians(q),
                    "eta": 0.0,
                    "throttle": 0.3,
                }
            )
            idx.append((i, j))
    kw = {k: v for k, v in (env_kwargs or {}).items() if k != "scenario"}
    res = run_episodes(predict, env_id, None, [0] * len(states), kw, normalizer, states=states)
    success = np.full((n, n), np.nan)
    loss = np.full((n, n), np.nan)
    for (i, j), m in zip(idx, res, strict=True):
        if m["termination_reason"] != "invalid_start":
            success[i, j] = float(m["recovered"])
            loss[i, j] = m["altitude_loss_m"]
    return alphas, qs, success, loss


def plot_map(alphas, qs, success, loss, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    ext = [qs[0], qs[-1], alphas[0], alphas[-1]]
    im = axes[0].imshow(
        success, origin="lower", extent=ext, aspect="auto", vmin=0, vmax=1, cmap="RdYlGn"
    )
    axes[0].set_title("recovered")
    fig.colorbar(im, ax=axes[0])
    im = axes[1].imshow(loss, origin="lower", extent=ext, aspect="auto", cmap="viridis")
    axes[1].set_title("altitude loss (m)")
    fig.colorbar(im, ax=axes[1])
    for ax in axes:
        ax.set_xlabel("initial pitch rate (deg/s)")
        ax.set_ylabel("initial alpha (deg)")
    fig.suptitle("recoverability map (V 30 m/s, gamma 0, eta 0, throttle 0.3; blank: invalid)")
    fig.tight_layout()
    _savefig(fig, path)
    plt.close(fig)


# --------------------------------------------------------------------------- suite
def _is_count(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def load_suite(path: str | os.PathLike) -> dict:
    """A benchmark suite: ``env_id``, optional ``env_kwargs`` and ``scenarios`` (each with
    ``seeds: [...]`` or ``seed_start`` and ``n_episodes``); raises ``ValueError`` with one
    line naming the bad field."""
    try:
        with open(path, encoding="utf-8") as f:
            suite = yaml.safe_load(f)
    except UnicodeDecodeError as e:
        raise ValueError(f"suite {path} is not UTF-8 text") from e
    if not isinstance(suite, dict) or "env_id" not in suite or "scenarios" not in suite:
        raise ValueError(f"suite {path}: needs env_id and scenarios")
    if not isinstance(suite["scenarios"], dict) or not suite["scenarios"]:
        raise ValueError(f"suite {path}: scenarios must be a non-empty mapping")
    if not isinstance(suite.get("env_kwargs") or {}, dict):
        raise ValueError(f"suite {path}: env_kwargs must be a mapping")
    out = {}
    for name, spec in suite["scenarios"].items():
        spec = spec or {}
        if not isinstance(spec, dict):
            raise ValueError(
                f"suite {path}: scenarios.{name} must be a mapping with 'seeds: [...]' or "
                f"'seed_start' and 'n_episodes', got {spec!r}"
            )
        where = f"suite {path}: scenarios.{name}"
        if "seeds" in spec:
            seeds = spec["seeds"]
            if not isinstance(seeds, list) or not seeds:
                raise ValueError(f"{where}.seeds must be a non-empty list, got {seeds!r}")
        else:
            start, n = spec.get("seed_start", 0), spec.get("n_episodes", 50)
            if not _is_count(n) or n <= 0:
                raise ValueError(f"{where}.n_episodes must be an integer >= 1, got {n!r}")
            if not _is_count(start) or start < 0:
                raise ValueError(f"{where}.seed_start must be an integer >= 0, got {start!r}")
            seeds = list(range(start, start + n))
        bad = [sd for sd in seeds if not _is_count(sd) or sd < 0]
        if bad:
            raise ValueError(f"{where}.seeds must be integers >= 0, got {bad[0]!r}")
        out[name] = [int(sd) for sd in seeds]
    suite["scenarios"] = out
    return suite


def run_suite(
    policy,
    suite: dict,
    out: Path | None,
    plots: bool = True,
    map_grid: int = 8,
    n_traj: int = 3,
    n_rerun: int = 0,
    normalize: bool = True,
    resolved: tuple | None = None,
) -> dict:
    """Evaluate every scenario of a suite; with ``out`` write results (and ``n_rerun``
    rerun recordings per scenario in ``out/recordings``). ``resolved``: the
    :func:`resolve_policy` triple of ``policy`` if already loaded."""
    env_id = suite["env_id"]
    env_kwargs = with_policy_observation(policy, suite.get("env_kwargs"))
    predict, norm, desc = resolved or resolve_policy(policy, env_id, env_kwargs, normalize)
    summaries, all_results, traj_runs = {}, {}, {}
    rerun_dir = out / "recordings" if (out is not None and n_rerun > 0) else None
    for name, seeds in suite["scenarios"].items():
        res = run_episodes(
            predict, env_id, name, seeds, env_kwargs, norm, rerun_dir=rerun_dir, n_rerun=n_rerun
        )
        summaries[name] = summarize(res)
        all_results[name] = res
        s = summaries[name]
        print(
            f"{name:>12}: success {s['success_rate']:6.1%} {_ci(s['success_rate_ci95'])}  "
            f"alt loss mean {_fmt(s['altitude_loss_mean_m'])} "
            f"{_ci(s['altitude_loss_mean_ci95_m'], '.1f')} m p95 "
            f"{_fmt(s['altitude_loss_p95_m'])} m  "
            f"t_rec {_fmt(s['time_to_recover_mean_s'], '.2f')} s  peak nz "
            f"{_fmt(s['peak_load_factor_g'], '.2f')} g  failures {s['failures'] or '-'}"
        )
        if plots and n_traj:
            traj_runs[name] = run_episodes(
                predict, env_id, name, seeds[:n_traj], env_kwargs, norm, record=True
            )
    report = {
        "policy": desc,
        "policy_sha256": policy_fingerprint(policy, normalize),
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "summary": summaries,
        "episodes": all_results,
    }
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "results.json", json.dumps(report, indent=1, default=_json))
        atomic_write_text(out / "results.md", markdown(desc, suite, summaries))
        if plots:
            plot_trajectories(traj_runs, out / "trajectories.png")
            if variant_of(env_id) == "longitudinal" and map_grid:
                a, q, s, loss = recoverability_map(predict, norm, env_id, env_kwargs, map_grid)
                plot_map(a, q, s, loss, out / "recoverability_map.png")
    return report


def _json(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(type(x))


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="gtm-eval", description=__doc__.splitlines()[0])
    ap.add_argument(
        "--policy",
        required=True,
        help="run dir, policy dir (model.zip + vecnormalize.pkl), model.zip or 'baseline'",
    )
    ap.add_argument("--suite", required=True, help="benchmark YAML (configs/benchmarks/*.yaml)")
    ap.add_argument("--out", default=None, help="directory for results.json/.md and plots")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--map-grid", type=int, default=8, help="recoverability map size (0: off)")
    ap.add_argument(
        "--env-kwargs",
        nargs="+",
        action="extend",
        default=[],
        metavar="KEY=VALUE",
        help="environment arguments over the suite's env_kwargs (values parsed "
        "as YAML), e.g. --env-kwargs aero=cunis2019 failure.nz_max=3",
    )
    ap.add_argument(
        "--record",
        type=int,
        default=1,
        metavar="N",
        help="rerun recordings of the first N episodes per scenario in "
        "OUT/recordings (needs --out and gtm-gym[rerun]; 0: off)",
    )
    ap.add_argument(
        "--scenarios",
        default=None,
        metavar="A,B",
        help="comma-separated subset of the suite's scenarios (default: all)",
    )
    ap.add_argument(
        "--no-normalize",
        action="store_true",
        help="evaluate a model that has no vecnormalize.pkl beside it on raw "
        "observations (otherwise refused)",
    )
    args = ap.parse_args(argv)
    # every argument, file and shape is checked here, before any episode runs (exit 2)
    if args.record < 0:
        return _usage_error(f"--record must be >= 0, got {args.record}")
    if args.map_grid < 0 or args.map_grid == 1:
        return _usage_error(f"--map-grid must be 0 (off) or >= 2, got {args.map_grid}")
    if args.record and args.out:
        try:
            import rerun  # noqa: F401
        except ImportError:
            return _usage_error(
                "--record needs rerun-sdk: pip install 'gtm-gym[rerun]' (or pass --record 0)"
            )
    try:
        suite = load_suite(args.suite)
        if args.scenarios is not None:
            suite["scenarios"] = select_scenarios(suite["scenarios"], args.scenarios)
        suite["env_kwargs"] = with_policy_observation(
            args.policy,
            merge_env_kwargs(suite.get("env_kwargs"), parse_env_kwargs(args.env_kwargs)),
        )
        check_env(suite["env_id"], suite["env_kwargs"], suite["scenarios"])
    except (OSError, ValueError, yaml.YAMLError) as e:
        return _usage_error(str(e))
    try:
        resolved = resolve_policy(
            args.policy, suite["env_id"], suite["env_kwargs"], normalize=not args.no_normalize
        )
    except PolicyLoadError as e:
        print(f"gtm-eval: error: {' '.join(str(e).split())}", file=sys.stderr)
        return EXIT_BAD_MODEL
    out = Path(args.out) if args.out else None
    if out is not None:
        try:
            check_writable(out)
        except OSError as e:
            return _usage_error(str(e))
    run_suite(
        args.policy,
        suite,
        out,
        plots=not args.no_plots,
        map_grid=args.map_grid,
        n_rerun=args.record,
        resolved=resolved,
    )
    return 0


def select_scenarios(scenarios: dict, names: str) -> dict:
    """The suite's ``scenarios`` restricted to the comma-separated ``names`` (in the suite's
    order); ``ValueError`` naming any name the suite does not have, and the allowed ones."""
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    if not wanted:
        raise ValueError(f"--scenarios is empty; the suite has: {', '.join(scenarios)}")
    unknown = [n for n in wanted if n not in scenarios]
    if unknown:
        raise ValueError(
            f"--scenarios {', '.join(unknown)} not in the suite; it has: {', '.join(scenarios)}"
        )
    return {k: v for k, v in scenarios.items() if k in wanted}


def _usage_error(message: str) -> int:
    print(f"gtm-eval: error: {' '.join(str(message).split())}", file=sys.stderr)
    return 2


def check_writable(folder: Path) -> None:
    """Create ``folder`` and a file in it now (then remove the file), so that an ``--out``
    that cannot be written is found before the episodes run, not after them; raises
    ``OSError`` naming the folder."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".write-test-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as e:
        raise OSError(f"--out {folder} cannot be written: {e.strerror or e}") from e


if __name__ == "__main__":
    sys.exit(main())
