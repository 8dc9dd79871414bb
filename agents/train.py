"""Train an SB3 agent (PPO, SAC or TD3) on a gtm_gym environment, CleanRL-style, top to bottom.

    gtm-train --config configs/longitudinal_ppo.yaml [--set key=value ...] [--out runs/]
    gtm-train --resume runs/longitudinal_ppo-20260101-120000

The YAML is RL Zoo style: ``env_id``, ``env_kwargs``, ``algo``, ``n_envs``, ``n_timesteps``,
``seed``, ``normalize`` (VecNormalize on observations), ``eval`` (``freq``, ``n_episodes``,
``scenarios``, ``seed`` or an explicit ``seeds`` list) and ``hyperparams`` passed to the
algorithm (``policy_kwargs`` as a
mapping; ``lin_3e-4`` linear schedules; ``activation_fn: tanh|relu|elu|leaky_relu``; TD3/SAC
``action_noise_std``). Strings are never evaluated. ``--set a.b=value`` overrides a key (the
value is parsed as YAML); ``--env-kwargs KEY=VALUE ...`` overrides ``env_kwargs`` keys.

The run directory ``runs/<name>-<YYYYmmdd-HHMMSS>/`` gets: config.yaml (resolved),
command.txt (one line per command that trained it: a ``--resume`` appends its own),
TensorBoard logs, model.zip, vecnormalize.pkl, best_model.zip (+ best_vecnormalize.pkl: the
first validation point with the highest success, ties going to the lower mean altitude
loss; a resume of a folder without one, such as a clone's, ranks only its own points),
metrics.csv (the evaluation curve), each written atomically;
model.zip and vecnormalize.pkl are also written at each validation, a checkpoint that
``--resume`` continues from even after a SIGKILL; ``--resume RUN --set n_timesteps=N`` trains
on to N steps (a linear learning rate goes on towards 0 at the new total), and ``--set
hyperparams.learning_rate=lin_1e-4`` (or a number) gives the continued steps a schedule of
their own: it starts at the resume and ends at N (:class:`PhaseSchedule`).
``RUN_DIR/.lock`` keeps a second trainer off the folder. Every config value is checked, and
the env and model are built, before the run folder is created: a bad one is a one-line
error (exit 2) that leaves nothing behind. Ctrl-C saves the model and statistics and exits
with status 130 (during training it stops at the next env step, after a validation already
running; a second Ctrl-C stops at once); before training starts it exits 130 with nothing to save.
"""

from __future__ import annotations

import argparse
import copy
import csv
import io
import math
import os
import pickle
import shlex
import shutil
import signal
import sys
import time
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import yaml

# gtm_gym (its compiled kernels), gymnasium, Stable-Baselines3 and torch are imported inside
# the functions: main() installs its Ctrl-C handler before those seconds of imports

DEFAULTS: dict[str, Any] = {
    "name": None,  # run name (default: the config file's stem)
    "env_id": "GTMStallRecoveryLongitudinal-v0",
    "env_kwargs": {},
    "algo": "ppo",
    "n_envs": 16,
    "n_timesteps": 100_000,
    "seed": 0,
    "normalize": True,
    "progress_bar": True,
    "device": "cpu",
    "eval": {"freq": 20_000, "n_episodes": 10, "scenarios": None, "seed": 10_000},
    "hyperparams": {"policy": "MlpPolicy"},
}
METRICS_FIELDS = ("timesteps", "success_rate", "mean_reward", "mean_altitude_loss", "wall_s")
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu", "gelu", "silu")
EXIT_INTERRUPTED = 130
EXIT_USAGE = 2
LOCK_NAME = ".lock"


def fail(message: str) -> NoReturn:
    """A user error: one line on stderr, exit status 2 (before anything is written)."""
    print(f"gtm-train: error: {' '.join(str(message).split())}", file=sys.stderr)
    raise SystemExit(EXIT_USAGE)


# --------------------------------------------------------------------------- config
def deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = (
            deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
        )
    return out


#: Config keys a ``--resume`` may not change (``--set``): the saved model was built with them.
RESUME_FIXED = ("env_id", "algo", "normalize", "hyperparams")
#: The hyperparameters a ``--resume`` may change: the schedule of the continued steps, and
#: the discount and GAE factors (scalars of the algorithm and its rollout buffer, not of the
#: networks: a load with them rebuilds the buffer; the value net then re-learns its targets).
DISCOUNT_HYPERPARAMS = ("gamma", "gae_lambda")  # in (0, 1]; passed to ``load`` on a resume
RESUME_SETTABLE = ("learning_rate", *DISCOUNT_HYPERPARAMS)


def resume_changes(cfg: dict, saved: dict) -> list[str]:
    """The :data:`RESUME_FIXED` keys ``cfg`` changes from the run's ``saved`` config
    (``hyperparams`` other than :data:`RESUME_SETTABLE`)."""

    def fixed(c: dict, k: str):
        v = c.get(k)
        if k == "hyperparams" and isinstance(v, dict):
            return {h: x for h, x in v.items() if h not in RESUME_SETTABLE}
        return v

    return [k for k in RESUME_FIXED if fixed(cfg, k) != fixed(saved, k)]


def apply_set(cfg: dict, assignments: Sequence[str]) -> dict:
    """``key.sub=value`` overrides; values parsed with ``yaml.safe_load``."""
    cfg = copy.deepcopy(cfg)
    for item in assignments:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            fail(f"--set expects key=value, got {item!r}")
        node = cfg
        parts = key.split(".")
        for p in parts[:-1]:
            if not isinstance(node.get(p), dict):
                node[p] = {}
            node = node[p]
        try:
            node[parts[-1]] = yaml.safe_load(raw)
        except yaml.YAMLError as e:
            fail(f"--set {item!r}: the value is not YAML ({str(e).splitlines()[0]})")
    return cfg


def linear_schedule(start: float):
    """Progress-remaining (1 -> 0) times ``start``."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * start

    return schedule


class PhaseSchedule:
    """A learning rate for the steps of a resumed run: ``base`` (a number, or a schedule of
    progress remaining 1 -> 0 such as :func:`linear_schedule`) stretched over the steps from
    the resume to the run's end. SB3's progress remaining is ``1 - steps / n_timesteps``
    over the whole run; at the resume it is ``start``, so the base sees ``p / start``."""

    def __init__(self, base: Any, start: float) -> None:
        if not 0.0 < start <= 1.0:
            raise ValueError(f"PhaseSchedule: start must be in (0, 1], got {start!r}")
        self.base, self.start = base, float(start)

    def __call__(self, progress_remaining: float) -> float:
        q = min(max(progress_remaining / self.start, 0.0), 1.0)
        return float(self.base(q)) if callable(self.base) else float(self.base)


def parse_hyperparams(hp: dict, algo: str, n_actions: int) -> dict:
    """Config hyperparameters -> keyword arguments of the SB3 algorithm (no eval)."""
    import torch.nn as nn
    from stable_baselines3.common.noise import NormalActionNoise

    hp = copy.deepcopy(hp)
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        v = hp.get(key)
        if isinstance(v, str):
            if not v.startswith("lin_"):
                raise ValueError(f"hyperparams.{key}: only 'lin_<float>' strings, got {v!r}")
            try:
                hp[key] = linear_schedule(float(v[4:]))
            except ValueError:
                raise ValueError(f"hyperparams.{key}: {v!r} is not lin_<float>") from None
    pk = hp.get("policy_kwargs")
    if pk is not None:
        if not isinstance(pk, dict):
            raise ValueError("hyperparams.policy_kwargs must be a mapping")
        pk = dict(pk)
        act = pk.get("activation_fn")
        if isinstance(act, str):
            if act not in ACTIVATIONS:
                raise ValueError(f"policy_kwargs.activation_fn must be one of {ACTIVATIONS}")
            names = {
                "tanh": "Tanh",
                "relu": "ReLU",
                "elu": "ELU",
                "leaky_relu": "LeakyReLU",
                "gelu": "GELU",
                "silu": "SiLU",
            }
            pk["activation_fn"] = getattr(nn, names[act])
        hp["policy_kwargs"] = pk
    std = hp.pop("action_noise_std", None)
    if std is not None and algo in ("td3", "sac"):
        hp["action_noise"] = NormalActionNoise(np.zeros(n_actions), float(std) * np.ones(n_actions))
    return hp


# --------------------------------------------------------------------------- io
def save_model(model, path: Path) -> None:
    from .evaluate import atomic_write

    def write(f):
        buf = io.BytesIO()
        model.save(buf)
        f.write(buf.getvalue())

    atomic_write(path, write, "wb")


def save_vecnormalize(vn, path: Path) -> None:
    from .evaluate import atomic_write

    if vn is not None:
        atomic_write(path, lambda f: pickle.dump(vn, f), "wb")


def write_metrics(path: Path, rows: list[dict]) -> None:
    from .evaluate import atomic_write

    def write(f):
        w = csv.DictWriter(f, fieldnames=METRICS_FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) for k in METRICS_FIELDS})

    atomic_write(path, write, "w")


def read_metrics(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# --------------------------------------------------------------------------- callback
class _StopRequest:
    """Ctrl-C / SIGTERM handler. While learning, the first signal asks the callback to stop
    at the next env step: a KeyboardInterrupt raised at an arbitrary point inside SB3, torch
    or TensorBoard's writer can leave a lock held and hang the exit. Outside learning, or on
    a second signal, it raises KeyboardInterrupt at once.

    A KeyboardInterrupt raised while Python runs a callback whose exceptions it ignores (a
    weakref callback of importlib's module locks, during the first seconds' imports) is
    printed as "Exception ignored" and lost: the signal is therefore also recorded, the
    message is silenced (``quiet_unraisable``) and the set-up raises it again once the
    model is built."""

    def __init__(self) -> None:
        self.learning = False
        self.requested = False

    def __call__(self, signum, frame) -> None:
        if self.learning and not self.requested:
            self.requested = True
            return
        self.requested = True
        raise KeyboardInterrupt

    @staticmethod
    def quiet_unraisable(default):
        """An ``sys.unraisablehook`` that drops the KeyboardInterrupts the handler raised
        where they cannot propagate (recorded in ``requested``) and passes the rest on."""

        def hook(unraisable) -> None:
            if unraisable.exc_type is not KeyboardInterrupt:
                default(unraisable)

        return hook


def make_eval_callback(
    cfg: dict, run_dir: Path, vecnorm, rows: list[dict], t0: float, stop: _StopRequest | None = None
):
    from stable_baselines3.common.callbacks import BaseCallback

    from .evaluate import ObsNormalizer, run_episodes, summarize

    ev = cfg["eval"]
    scenarios = ev.get("scenarios") or [cfg["env_kwargs"].get("scenario", "mixed")]
    if ev.get("seeds"):
        seeds = [int(x) for x in ev["seeds"]]
    else:
        seeds = list(range(int(ev["seed"]), int(ev["seed"]) + int(ev["n_episodes"])))
    env_kwargs = {k: v for k, v in cfg["env_kwargs"].items() if k != "scenario"}
    # rerun recordings of the first validation episode per scenario (recordings/latest, and
    # recordings/best for the best model); eval.record: 0 turns them off
    n_record = int(ev.get("record", 1))
    if n_record:
        try:
            import rerun  # noqa: F401
        except ImportError:
            n_record = 0

    class EvalCallback(BaseCallback):
        """At each multiple of ``eval.freq`` steps: the fixed validation upsets, then a
        checkpoint (``vecnormalize.pkl``, then ``model.zip``, each atomic; a run killed even
        with SIGKILL resumes from it); keep the best model."""

        def __init__(self):
            super().__init__()
            self.freq = int(ev["freq"])
            self.next_eval = self.freq
            # the best model to beat is the folder's best_model.zip; a folder without one (a
            # clone's, a copied policy's) keeps the earlier rows, but their best model is not
            # there, so the first validation of this run is its best so far
            ranks = map(validation_rank, rows) if (run_dir / "best_model.zip").is_file() else ()
            self.best = max(ranks, default=(-1.0, -math.inf))

        def _on_training_start(self) -> None:
            # the next multiple of freq after the current count: a resumed run does not
            # re-run the validations it missed (they would all come at once)
            self.next_eval = (self.num_timesteps // self.freq + 1) * self.freq

        def _on_step(self) -> bool:
            if stop is not None and stop.requested:
                return False  # Ctrl-C: learn() returns, main() saves and exits 130
            if self.num_timesteps >= self.next_eval:
                self.next_eval = (self.num_timesteps // self.freq + 1) * self.freq
                self.evaluate()
                save_vecnormalize(vecnorm, run_dir / "vecnormalize.pkl")
                save_model(self.model, run_dir / "model.zip")
            return True

        def evaluate(self):
            norm = ObsNormalizer(vecnorm) if vecnorm is not None else None
            res = []
            latest = run_dir / "recordings" / "latest" if n_record else None
            for sc in scenarios:
                res += run_episodes(
                    lambda o: self.model.predict(o, deterministic=True)[0],
                    cfg["env_id"],
                    sc,
                    seeds,
                    env_kwargs,
                    norm,
                    rerun_dir=latest,
                    n_rerun=n_record,
                )
            s = summarize(res)
            row = {
                "timesteps": self.num_timesteps,
                "success_rate": s["success_rate"],
                "mean_reward": s["mean_return"],
                "mean_altitude_loss": s["altitude_loss_mean_m"],
                "wall_s": round(time.time() - t0, 1),
            }
            rows.append(row)
            write_metrics(run_dir / "metrics.csv", rows)
            self.logger.record("eval/success_rate", s["success_rate"])
            self.logger.record("eval/mean_reward", s["mean_return"])
            self.logger.record("eval/mean_altitude_loss", s["altitude_loss_mean_m"])
            rank = validation_rank(row)
            if rank > self.best:
                self.best = rank
                save_model(self.model, run_dir / "best_model.zip")
                save_vecnormalize(vecnorm, run_dir / "best_vecnormalize.pkl")
                if latest is not None:
                    _replace_dir(latest, run_dir / "recordings" / "best")

    return EvalCallback()


def validation_rank(row: dict) -> tuple[float, float]:
    """How good a validation point is: higher success first, then (among equal success)
    lower mean altitude loss. Success saturates where some validation upsets are beyond
    recovery (the 2018 fit's steep nose_low draws), and the altitude loss still tells the
    points apart; a point without a loss figure ranks last among its equals."""
    loss = row.get("mean_altitude_loss")
    try:
        loss = float(loss)
    except (TypeError, ValueError):
        loss = math.nan
    return float(row["success_rate"]), (-loss if math.isfinite(loss) else -math.inf)


def _replace_dir(src: Path, dst: Path) -> None:
    """Copy ``src`` to ``dst`` so that ``dst`` is never half-written (copy, then rename)."""
    tmp = dst.with_name(dst.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(src, tmp)
    shutil.rmtree(dst, ignore_errors=True)
    os.replace(tmp, dst)


# --------------------------------------------------------------------------- main
def build_env(cfg: dict):
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from gtm_gym.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(
        cfg["env_id"], int(cfg["n_envs"]), int(cfg["seed"]), **cfg["env_kwargs"]
    )
    venv = VecMonitor(venv)
    vecnorm = None
    if cfg["normalize"]:
        vecnorm = venv = VecNormalize(venv, norm_obs=True, norm_reward=False)
    return venv, vecnorm


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="gtm-train", description=__doc__.splitlines()[0])
    ap.add_argument("--config", help="training YAML (configs/*.yaml)")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key (dotted, value parsed as YAML)",
    )
    ap.add_argument(
        "--env-kwargs",
        nargs="+",
        action="extend",
        default=[],
        metavar="KEY=VALUE",
        help="environment arguments over the config's env_kwargs (values parsed "
        "as YAML), e.g. --env-kwargs aero=cunis2019 scenario=stall",
    )
    ap.add_argument("--out", default="runs", help="parent directory of the run directory")
    ap.add_argument("--resume", metavar="RUN_DIR", help="continue a run from its directory")
    ap.add_argument(
        "--engine",
        choices=("sb3", "rllib"),
        default="sb3",
        help="sb3 (default) or rllib: PPO on Ray RLlib (local, or RAY_ADDRESS), "
        "needs gtm-gym[rllib]",
    )
    ap.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        metavar="S",
        help="train one run per seed in local processes, then aggregate "
        "(IQM, bootstrap intervals, learning curves with bands)",
    )
    ap.add_argument("--jobs", type=int, default=1, help="with --seeds: runs at a time")
    ap.add_argument(
        "--num-env-runners",
        type=int,
        default=2,
        help="RLlib env runners (processes sampling n_envs aircraft each)",
    )
    args = ap.parse_args(argv)
    if not args.config and not args.resume:
        ap.error("one of --config or --resume is required")
    return args


def _main_seeds(args) -> int:
    from . import multiseed

    if args.resume or not args.config:
        raise SystemExit("gtm-train: error: --seeds needs --config (and no --resume)")
    extra = [x for kv in args.set for x in ("--set", kv)]
    if args.engine != "sb3":
        extra += ["--engine", args.engine, "--num-env-runners", str(args.num_env_runners)]
    group = multiseed.run_seeds(args.config, args.seeds, args.out, args.jobs, extra)
    agg = multiseed.aggregate(group)
    print(f"group dir: {group}")
    print(multiseed.markdown(agg))
    return 0


def _read_yaml(path: Path, what: str) -> dict:
    """A YAML mapping from ``path`` ({} if empty); anything else is a one-line error."""
    try:
        with open(path, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except FileNotFoundError:
        fail(f"{what} {path} does not exist")
    except IsADirectoryError:
        fail(f"{what} {path} is a folder, not a YAML file")
    except UnicodeDecodeError:
        fail(f"{what} {path} is not UTF-8 text")
    except OSError as e:
        fail(f"{what} {path} cannot be read: {e.strerror or e}")
    except yaml.YAMLError as e:
        fail(f"{what} {path} is not valid YAML: {e}")
    if data is None:
        return {}
    if not isinstance(data, dict):
        fail(f"{what} {path} must hold a mapping, got {type(data).__name__}")
    return data


def _whole(v: Any, lo: int) -> bool:
    """An integer (or an integral float such as YAML's 3.0e6) >= ``lo``, not a bool."""
    ok = isinstance(v, (int, float)) and not isinstance(v, bool)
    return ok and math.isfinite(v) and float(v).is_integer() and v >= lo


def check_config(cfg: dict) -> None:
    """The keys and values of a resolved config (before any env, model or run folder);
    one-line errors naming the key."""
    from .evaluate import ALGOS

    unknown = sorted(set(cfg) - set(DEFAULTS))
    if unknown:
        fail(f"unknown config keys {unknown}; allowed: {', '.join(sorted(DEFAULTS))}")
    name = cfg.get("name")
    if name is not None and (
        not isinstance(name, str) or not name or "/" in name or "\\" in name or name in (".", "..")
    ):
        fail(f"name must be a folder name (no '/'), got {name!r}")
    if cfg["algo"] not in ALGOS:
        fail(f"algo must be one of {ALGOS}, got {cfg['algo']!r}")
    for key, lo in (("n_envs", 1), ("n_timesteps", 0), ("seed", 0)):
        if not _whole(cfg[key], lo):
            fail(f"{key} must be a whole number >= {lo}, got {cfg[key]!r}")
    for key in ("normalize", "progress_bar"):
        if not isinstance(cfg[key], bool):
            fail(f"{key} must be true or false, got {cfg[key]!r}")
    _check_eval(cfg["eval"])
    if not isinstance(cfg["hyperparams"], dict):
        fail(f"hyperparams must be a mapping, got {cfg['hyperparams']!r}")
    for key in DISCOUNT_HYPERPARAMS:
        v = cfg["hyperparams"].get(key)
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and 0.0 < v <= 1.0
        if v is not None and not ok:
            fail(f"hyperparams.{key} must be a number in (0, 1], got {v!r}")
    if not isinstance(cfg["env_kwargs"], dict):
        fail(f"env_kwargs must be a mapping, got {cfg['env_kwargs']!r}")


def _check_eval(ev: Any) -> None:
    if not isinstance(ev, dict):
        fail(f"eval must be a mapping, got {ev!r}")
    for key, lo in (("freq", 1), ("n_episodes", 1), ("seed", 0), ("record", 0)):
        if key in ev and not _whole(ev[key], lo):
            fail(f"eval.{key} must be a whole number >= {lo}, got {ev[key]!r}")
    seeds = ev.get("seeds")
    if seeds is not None and (not isinstance(seeds, list) or not all(_whole(x, 0) for x in seeds)):
        fail(f"eval.seeds must be a list of whole numbers >= 0, got {seeds!r}")
    sc = ev.get("scenarios")
    if sc is not None and (not isinstance(sc, list) or not all(isinstance(x, str) for x in sc)):
        fail(f"eval.scenarios must be a list of scenario names, got {sc!r}")


class RunLock:
    """``RUN_DIR/.lock``: one trainer per run folder.

    The lock is an ``flock`` on that file (the kernel releases it when its process dies,
    even by SIGKILL), and the file holds the trainer's pid for the message. Where
    ``fcntl`` is missing, the file's existence is the lock and a pid that is no longer
    alive marks it stale. A stale lock is taken over.
    """

    def __init__(self, run_dir: Path) -> None:
        self.path = Path(run_dir) / LOCK_NAME
        self.fd: int | None = None

    def _holder(self) -> str:
        try:
            return self.path.read_text().strip() or "?"
        except OSError:
            return "?"

    def _refuse(self) -> NoReturn:
        fail(
            f"run folder {self.path.parent} is in use by another gtm-train (pid "
            f"{self._holder()}); wait for it or stop it"
        )

    def acquire(self) -> None:
        if self.fd is not None:
            return
        try:
            import fcntl
        except ImportError:  # not POSIX
            return self._acquire_by_pid()
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            fail(f"cannot lock run folder {self.path.parent}: {e.strerror or e}")
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            self._refuse()
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self.fd = fd

    def _acquire_by_pid(self) -> None:
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                holder = self._holder()
                pid = int(holder) if holder.isdigit() else 0
                if pid and pid != os.getpid() and _alive(pid):
                    self._refuse()
                self.path.unlink(missing_ok=True)  # stale: its trainer is gone
                continue
            os.write(fd, f"{os.getpid()}\n".encode())
            self.fd = fd
            return
        fail(f"cannot lock run folder {self.path.parent}")

    def release(self) -> None:
        if self.fd is not None:
            self.path.unlink(missing_ok=True)
            os.close(self.fd)  # closing the file releases the flock
            self.fd = None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    if args.seeds:
        return _main_seeds(args)
    # Ctrl-C (and SIGTERM, and SIGINT even in a background job) -> KeyboardInterrupt -> save
    stop = _StopRequest()  # per run: an interrupted earlier main() in this process is forgotten
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    default_unraisable = sys.unraisablehook
    sys.unraisablehook = stop.quiet_unraisable(default_unraisable)
    try:
        return _main(args, argv, stop)
    except KeyboardInterrupt:  # before training started (imports, env, model): nothing to save
        print("gtm-train: interrupted before training started; nothing saved", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        sys.unraisablehook = default_unraisable


def _main(args, argv, stop: _StopRequest) -> int:
    # 1. configuration: everything is checked before a run folder exists -----------
    from .evaluate import check_env, merge_env_kwargs, parse_env_kwargs

    if args.resume:
        run_dir = Path(args.resume)
        if not run_dir.is_dir():
            fail(f"--resume {run_dir}: no such run folder")
        cfg = _read_yaml(run_dir / "config.yaml", "run config")
        if args.engine == "sb3" and not (run_dir / "model.zip").is_file():
            fail(
                f"--resume {run_dir}: no model.zip (the run was stopped before its first "
                "validation wrote a checkpoint)"
            )
        saved = deep_merge(DEFAULTS, cfg)
        cfg = apply_set(saved, args.set)
        # the loaded model keeps what it was built with: a changed value would be recorded
        # in config.yaml but not used
        changed = resume_changes(cfg, saved)
        if changed:
            fail(
                f"--resume {run_dir}: {', '.join(changed)} cannot change when a run is resumed "
                "(the saved model keeps the values it was built with; of the hyperparams only "
                f"{', '.join(RESUME_SETTABLE)}); start a new run with --config instead"
            )
        new_lr = cfg["hyperparams"].get("learning_rate") != saved["hyperparams"].get(
            "learning_rate"
        )
    else:
        new_lr = False
        user = _read_yaml(Path(args.config), "config")
        cfg = apply_set(deep_merge(DEFAULTS, user), args.set)
        cfg["name"] = cfg.get("name") or Path(args.config).stem
        run_dir = Path(args.out) / f"{cfg['name']}-{time.strftime('%Y%m%d-%H%M%S')}"
    check_config(cfg)
    try:
        cfg["env_kwargs"] = merge_env_kwargs(
            cfg.get("env_kwargs"), parse_env_kwargs(args.env_kwargs)
        )
        check_env(cfg["env_id"], cfg["env_kwargs"], cfg["eval"].get("scenarios") or ())
    except ValueError as e:
        fail(str(e))
    if args.engine == "rllib" and args.resume:
        fail("--resume is not supported with --engine rllib")

    lock = None
    if args.resume:  # refused before the model is loaded if another trainer holds it
        lock = RunLock(run_dir)
        lock.acquire()
    try:
        built = None if args.engine == "rllib" else _build(cfg, run_dir, args.resume, new_lr)
        _raise_if_swallowed(stop, built)
        created = not args.resume
        if created:
            try:
                run_dir.mkdir(parents=True, exist_ok=False)
            except OSError as e:
                if built is not None:
                    built[0].close()
                fail(f"--out {args.out}: cannot create the run folder {run_dir}: {e.strerror or e}")
            lock = RunLock(run_dir)
        try:
            lock.acquire()  # (held already on resume: acquire is then a no-op)
            return _train(args, argv, stop, cfg, run_dir, built)
        except BaseException:
            if created and not _has_checkpoint(run_dir):
                lock.release()
                shutil.rmtree(run_dir, ignore_errors=True)  # no orphan run folder
            raise
    finally:
        if lock is not None:
            lock.release()


def _raise_if_swallowed(stop: _StopRequest, built) -> None:
    """A Ctrl-C that Python dropped during the imports (see _StopRequest) stops the run
    here, before its folder exists."""
    if stop.requested:
        if built is not None:
            built[0].close()
        raise KeyboardInterrupt


def _has_checkpoint(run_dir: Path) -> bool:
    return (run_dir / "model.zip").is_file() or (run_dir / "checkpoint").is_dir()


def _build(cfg: dict, run_dir: Path, resume: bool, new_lr: bool = False):
    """``(venv, vecnorm, model)``; a model the config's hyperparameters cannot build is a
    one-line error (no run folder yet for a new run). ``new_lr``: the resume changed
    ``learning_rate``, which then runs as a :class:`PhaseSchedule` from the resume to
    ``n_timesteps``."""
    import inspect

    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)  # small MLPs: one thread is fastest, and leaves a core for physics
    algo_cls = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[cfg["algo"]]
    allowed = set(inspect.signature(algo_cls.__init__).parameters) - {"self", "env"}
    allowed.add("action_noise_std")
    unknown = sorted(set(cfg["hyperparams"]) - allowed)
    if unknown:
        fail(f"hyperparams {unknown} are not arguments of {algo_cls.__name__}")
    try:
        hp = parse_hyperparams(cfg["hyperparams"], cfg["algo"], 1)
    except (ValueError, TypeError) as e:
        fail(str(e))
    venv, vecnorm = build_env(cfg)
    try:
        if resume:
            if vecnorm is not None:
                vn_path = run_dir / "vecnormalize.pkl"
                if not vn_path.is_file():
                    fail(f"--resume {run_dir}: model.zip has no vecnormalize.pkl beside it")
                venv = vecnorm = VecNormalize.load(str(vn_path), venv.venv)
                vecnorm.training = True
            # the saved values, unless the resume's config sets others (the buffer is built
            # from them at load)
            overrides: dict = {
                k: float(cfg["hyperparams"][k])
                for k in DISCOUNT_HYPERPARAMS
                if k in cfg["hyperparams"]
            }
            # the config's seed: the load reseeds the envs, torch and the action space with
            # the model's, so a resume's --set seed=N was recorded in config.yaml but unused
            overrides["seed"] = int(cfg["seed"])
            model = algo_cls.load(
                str(run_dir / "model.zip"),
                env=venv,
                device=cfg["device"],
                tensorboard_log=str(run_dir),
                custom_objects=overrides,
            )
            if new_lr and model.num_timesteps < int(cfg["n_timesteps"]):
                start = 1.0 - model.num_timesteps / int(cfg["n_timesteps"])
                # SB3 steps the optimiser by lr_schedule; a load rebuilds it from learning_rate
                model.learning_rate = model.lr_schedule = PhaseSchedule(hp["learning_rate"], start)
        else:
            hp = parse_hyperparams(cfg["hyperparams"], cfg["algo"], venv.action_space.shape[0])
            policy = hp.pop("policy", "MlpPolicy")
            model = algo_cls(
                policy,
                venv,
                seed=int(cfg["seed"]),
                device=cfg["device"],
                tensorboard_log=str(run_dir),
                verbose=0,
                **hp,
            )
    except (
        ValueError,
        TypeError,
        AssertionError,
        KeyError,
        EOFError,
        OSError,
        zipfile.BadZipFile,
        pickle.UnpicklingError,
    ) as e:
        venv.close()
        what = f"resume from {run_dir / 'model.zip'}" if resume else f"build {algo_cls.__name__}"
        fail(f"cannot {what} with this config: {type(e).__name__}: {e}")
    except BaseException:
        venv.close()
        raise
    return venv, vecnorm, model


def _train(args, argv, stop: _StopRequest, cfg: dict, run_dir: Path, built) -> int:
    from .evaluate import atomic_write_text

    atomic_write_text(run_dir / "config.yaml", yaml.safe_dump(cfg, sort_keys=False))
    cmd = shlex.join(["gtm-train", *(sys.argv[1:] if argv is None else argv)])
    # a resumed run appends its command: the file is the run's whole history (a --resume
    # with --set may change the config for the steps after it)
    before = ""
    if args.resume and (run_dir / "command.txt").is_file():
        before = (run_dir / "command.txt").read_text(encoding="utf-8")
    atomic_write_text(run_dir / "command.txt", before + cmd + "\n")

    if args.engine == "rllib":
        from . import rllib_train

        return rllib_train.main(cfg, run_dir, args.num_env_runners, write_metrics)

    # 2.-3. the seeded environment and the algorithm, built by _build ---------------
    venv, vecnorm, model = built
    remaining = int(cfg["n_timesteps"]) - (model.num_timesteps if args.resume else 0)

    # 4. learn, evaluating on the fixed validation upsets ------------------------
    rows = read_metrics(run_dir / "metrics.csv") if args.resume else []
    # rows after the checkpoint (a kill between a validation and its checkpoint) are redone
    rows = [r for r in rows if int(float(r["timesteps"])) <= model.num_timesteps]
    t0 = time.time()
    callback = make_eval_callback(cfg, run_dir, vecnorm, rows, t0, stop)
    status = 0
    start_steps = model.num_timesteps
    try:
        if remaining > 0:
            stop.learning = True
            try:
                model.learn(
                    total_timesteps=remaining,
                    callback=callback,
                    progress_bar=bool(cfg["progress_bar"]),
                    tb_log_name="tb",
                    reset_num_timesteps=not args.resume,
                )
            finally:
                stop.learning = False
        if stop.requested:
            raise KeyboardInterrupt
        if not rows or int(float(rows[-1]["timesteps"])) != model.num_timesteps:
            callback.evaluate()  # the final point of the curve (unless a validation just was)
    except KeyboardInterrupt:
        print("\ngtm-train: interrupted, saving model and statistics", file=sys.stderr)
        status = EXIT_INTERRUPTED
    finally:
        save_vecnormalize(vecnorm, run_dir / "vecnormalize.pkl")
        save_model(model, run_dir / "model.zip")
        if not (run_dir / "best_model.zip").is_file():
            save_vecnormalize(vecnorm, run_dir / "best_vecnormalize.pkl")
            save_model(model, run_dir / "best_model.zip")
        venv.close()
    wall = time.time() - t0
    steps = model.num_timesteps - start_steps
    best = max((float(r["success_rate"]) for r in rows), default=float("nan"))
    print(
        f"run dir: {run_dir}\nsteps: {steps} in {wall:.0f} s ({steps / max(wall, 1e-9):.0f} "
        f"steps/s); best validation success {best:.0%}"
    )
    return status


if __name__ == "__main__":
    sys.exit(main())
