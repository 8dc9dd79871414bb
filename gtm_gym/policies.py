"""Load a trained policy: a Stable-Baselines3 model and the observation normalisation saved
beside it (``VecNormalize``), applied with ``training=False``.

Needs the ``train`` extra (``pip install 'gtm-gym[train]'``: stable-baselines3, torch);
nothing here imports them until a file is loaded, and a missing extra raises an
``ImportError`` that names it. Used by ``gtm-eval`` (:mod:`agents.evaluate`) and
``gtm-gym replay --policy``.

Accepted locations (:func:`load_policy`): a training run directory (``best_model.zip`` and
``best_vecnormalize.pkl``, else ``model.zip`` and ``vecnormalize.pkl``), a shipped policy
directory such as ``agents/pretrained/longitudinal`` (``model.zip`` + ``vecnormalize.pkl``),
or a ``model.zip`` path (with its ``vecnormalize.pkl`` neighbour). The normalisation file is
required unless ``normalize=False`` or the run's ``config.yaml`` says ``normalize: false``.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ALGOS = ("ppo", "sac", "td3")
TRAIN_EXTRA_HINT = "pip install 'gtm-gym[train]'"


class PolicyLoadError(RuntimeError):
    """A model or normalisation file that is missing or cannot be read."""


def _missing_extra(e: ImportError) -> ImportError:
    return ImportError(
        f"loading a trained policy needs stable-baselines3 and torch ({e}): {TRAIN_EXTRA_HINT}"
    )


def _algo_class(name: str) -> Any:
    try:
        import stable_baselines3 as sb3
    except ImportError as e:
        raise _missing_extra(e) from e
    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[name]


class ObsNormalizer:
    """A snapshot of a ``VecNormalize``'s observation statistics, applied without updating
    them (what ``VecNormalize.normalize_obs`` does with ``training=False``)."""

    def __init__(self, vecnormalize: Any) -> None:
        rms = vecnormalize.obs_rms
        self.mean = np.array(rms.mean, dtype=np.float64)
        self.std = np.sqrt(np.array(rms.var, dtype=np.float64) + vecnormalize.epsilon)
        self.clip = float(vecnormalize.clip_obs)
        self.enabled = bool(vecnormalize.norm_obs)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if not self.enabled:
            return obs
        return np.clip((obs - self.mean) / self.std, -self.clip, self.clip).astype(np.float32)


def load_vecnormalize(path: str | os.PathLike) -> Any:
    """A ``VecNormalize`` from its pickle, set to ``training=False``."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            vn = pickle.load(f)
    except OSError as e:
        raise PolicyLoadError(f"cannot read normalisation file {path}: {e}") from e
    except ModuleNotFoundError as e:
        if (e.name or "").split(".")[0] in ("stable_baselines3", "torch"):
            raise _missing_extra(e) from e
        raise PolicyLoadError(f"normalisation file {path} is corrupt: {e}") from e
    except Exception as e:  # unpickling errors come in many types
        raise PolicyLoadError(f"normalisation file {path} is corrupt: {e}") from e
    if not hasattr(vn, "normalize_obs"):
        raise PolicyLoadError(f"normalisation file {path} does not hold a VecNormalize")
    vn.training = False
    return vn


def run_config(model: str | os.PathLike) -> dict:
    """The training ``config.yaml`` beside a model file (``{}`` if there is none).

    A file that is not UTF-8 YAML holding a mapping, or whose ``algo`` is not one of
    :data:`ALGOS`, raises :class:`PolicyLoadError` naming it."""
    cfg = Path(model).parent / "config.yaml"
    if not cfg.is_file():
        return {}
    try:
        data = yaml.safe_load(cfg.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        first = " ".join(str(e).split())
        raise PolicyLoadError(f"config {cfg} beside the model cannot be read: {first}") from e
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise PolicyLoadError(
            f"config {cfg} beside the model must hold a mapping, got {type(data).__name__}"
        )
    algo = data.get("algo")
    if algo is not None and algo not in ALGOS:
        raise PolicyLoadError(f"config {cfg}: algo must be one of {ALGOS}, got {algo!r}")
    return data


#: What an inference load puts in place of the saved learning-rate schedules: a resumed run
#: pickles its schedule as an object of the training tools (``agents.train.PhaseSchedule``),
#: and unpickling it would import them; flying a policy never steps its optimiser. Both keys:
#: SB3 saves both, and a key given here is not unpickled (``lr_schedule`` is rebuilt at load).
_INFERENCE_SCHEDULES = {"learning_rate": 0.0, "lr_schedule": lambda _progress: 0.0}


def load_model(path: str | os.PathLike, algo: str | None = None, *, training: bool = False) -> Any:
    """An SB3 model from a zip (the algorithm from the run's config.yaml or tried in turn).
    Without ``training`` its learning-rate schedules are not unpickled (they are replaced by
    0): enough to fly it, not to train it on; a model to be trained further and saved (the
    behaviour clone) needs ``training=True``."""
    path = Path(path)
    if not path.is_file():
        raise PolicyLoadError(f"model file not found: {path}")
    if not zipfile.is_zipfile(path):
        raise PolicyLoadError(f"model file {path} is corrupt (not a zip archive)")
    if algo is None:
        algo = run_config(path).get("algo")
    names = [algo] if algo else list(ALGOS)
    errors = []
    for name in names:
        cls = _algo_class(name)  # ImportError (the extra) is not a load error: let it out
        try:
            return cls.load(
                str(path), device="cpu", custom_objects=None if training else _INFERENCE_SCHEDULES
            )
        except Exception as e:  # whatever this algorithm fails on, try the next one
            errors.append(f"{name}: {e}")
    raise PolicyLoadError(f"cannot load model file {path}: {'; '.join(errors)}")


@dataclass(frozen=True)
class LoadedPolicy:
    """A loaded model and its normaliser. ``policy(obs_batch)`` -> deterministic actions
    (the raw env observations, normalised here); ``description``: the model file."""

    model: Any
    normalizer: ObsNormalizer | None
    description: str

    def predict(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic actions for already normalised observations (a batch)."""
        return self.model.predict(obs, deterministic=True)[0]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = obs if self.normalizer is None else self.normalizer(obs)
        return self.predict(x)


def model_path(policy: str | os.PathLike) -> Path:
    """The model file a run directory, policy directory or model path stands for."""
    path = Path(policy)
    if path.is_dir():
        best = path / "best_model.zip"
        path = best if best.is_file() else path / "model.zip"
        if not path.is_file():
            raise PolicyLoadError(f"no best_model.zip or model.zip in {path.parent}")
    return path


#: Env arguments that shape the observation a policy was trained on: an evaluation flies
#: the policy with the values of its training run (``config.yaml``) unless it sets them.
OBSERVATION_KEYS = ("observation", "observation_history")


def observation_kwargs(policy: str | os.PathLike) -> dict[str, Any]:
    """The observation-shaping env arguments (:data:`OBSERVATION_KEYS`) of the run that
    trained ``policy`` (a run or policy directory or a model path), from its
    ``config.yaml``; ``{}`` without one."""
    env_kwargs = run_config(model_path(policy)).get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        return {}
    return {k: env_kwargs[k] for k in OBSERVATION_KEYS if k in env_kwargs}


def _normalizer_candidates(model_file: Path) -> list[Path]:
    """The normalisation files that may belong to a model file, in the order tried."""
    parent = model_file.parent
    if model_file.name == "best_model.zip":
        return [parent / "best_vecnormalize.pkl", parent / "vecnormalize.pkl"]
    return [parent / "vecnormalize.pkl"]


def policy_sha256(policy: str | os.PathLike, *, normalize: bool = True) -> str:
    """A fingerprint of the files :func:`load_policy` reads for ``policy``: the model file
    and (with ``normalize``) the normalisation file beside it, names and bytes. Results made
    with another policy file carry another fingerprint (a results cache can tell)."""
    path = model_path(policy)
    files = [path]
    if normalize:
        files += [p for p in _normalizer_candidates(path) if p.is_file()][:1]
    digest = hashlib.sha256()
    for f in files:
        digest.update(f.name.encode() + b"\0")
        digest.update(f.read_bytes())
    return digest.hexdigest()


def load_policy(
    policy: str | os.PathLike,
    *,
    normalize: bool = True,
    observation_shape: tuple[int, ...] | None = None,
    action_shape: tuple[int, ...] | None = None,
    training: bool = False,
) -> LoadedPolicy:
    """The model and normalisation of a run directory, a policy directory or a model.zip.

    With ``normalize`` (the default) the normalisation file saved beside the model is
    required: a model trained on normalised observations that saw raw ones would fly
    blind. Without it (``normalize=False``, ``gtm-eval --no-normalize``), or when the run's
    config.yaml says ``normalize: false``, the model gets raw observations. Given the
    env's ``observation_shape`` and ``action_shape``, a model or a normalisation of other
    shapes (a policy of the other variant) is refused. Every refusal is a
    :class:`PolicyLoadError` naming the file. ``training``: as :func:`load_model`.
    """
    path = model_path(policy)
    if not path.is_file():
        raise PolicyLoadError(f"model file not found: {path}")
    if not zipfile.is_zipfile(path):
        raise PolicyLoadError(f"model file {path} is corrupt (not a zip archive)")
    cfg = run_config(path)
    candidates = _normalizer_candidates(path)
    vn_path = next((p for p in candidates if p.is_file()), None) if normalize else None
    if normalize and vn_path is None and cfg.get("normalize", True) is not False:
        raise PolicyLoadError(
            f"no {candidates[-1].name} beside {path}: the policy would see raw observations "
            "(to evaluate it without normalisation anyway: --no-normalize)"
        )
    model = load_model(path, cfg.get("algo"), training=training)
    trained_on = f" (trained on {cfg['env_id']})" if isinstance(cfg.get("env_id"), str) else ""
    m_obs = getattr(model.observation_space, "shape", None)
    m_act = getattr(model.action_space, "shape", None)
    if (observation_shape is not None and m_obs != tuple(observation_shape)) or (
        action_shape is not None and m_act != tuple(action_shape)
    ):
        raise PolicyLoadError(
            f"model {path} takes observations of shape {m_obs} and gives actions of shape "
            f"{m_act}{trained_on}, but the env has observations {tuple(observation_shape or ())} "
            f"and actions {tuple(action_shape or ())}"
        )
    norm = ObsNormalizer(load_vecnormalize(vn_path)) if vn_path is not None else None
    if norm is not None:
        shape = m_obs if observation_shape is None else tuple(observation_shape)
        if shape is not None and norm.mean.shape != tuple(shape):
            raise PolicyLoadError(
                f"normalisation file {vn_path} is for observations of shape "
                f"{norm.mean.shape}, but the model and env take {tuple(shape)}"
            )
    return LoadedPolicy(model, norm, str(path))


PredictFn = Callable[[np.ndarray], np.ndarray]
