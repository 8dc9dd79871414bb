"""Policy loading in the library (gtm_gym.policies), the CLI without a path hack, packaging."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym
from gtm_gym import policies

ROOT = Path(__file__).resolve().parents[1]
LONG = "GTMStallRecoveryLongitudinal-v0"
PRETRAINED = ROOT / "agents" / "pretrained" / "longitudinal"


def _run(code: str, cwd: Path) -> str:
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        check=True,
    ).stdout


def test_importing_policies_does_not_load_sb3(tmp_path):
    out = _run("import sys, gtm_gym.policies; print('stable_baselines3' in sys.modules)", tmp_path)
    assert out.split()[-1] == "False"


def test_missing_train_extra_is_named(tmp_path, monkeypatch):
    model = tmp_path / "model.zip"
    import zipfile

    with zipfile.ZipFile(model, "w") as z:
        z.writestr("data", "{}")
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import raises ImportError
    with pytest.raises(ImportError, match=r"gtm-gym\[train\]"):
        policies.load_model(model, algo="ppo")


def test_load_errors(tmp_path):
    with pytest.raises(policies.PolicyLoadError, match="model.zip"):
        policies.load_policy(tmp_path)
    (tmp_path / "model.zip").write_bytes(b"not a zip")
    with pytest.raises(policies.PolicyLoadError, match="corrupt"):
        policies.load_policy(tmp_path)
    (tmp_path / "vecnormalize.pkl").write_bytes(b"\x80\x04junk")
    with pytest.raises(policies.PolicyLoadError, match="corrupt"):
        policies.load_vecnormalize(tmp_path / "vecnormalize.pkl")


def test_loaded_policy_normalises_and_matches_the_evaluator():
    pytest.importorskip("stable_baselines3")
    if not (PRETRAINED / "model.zip").is_file():
        pytest.skip("no pretrained longitudinal policy")
    from agents.evaluate import resolve_policy

    loaded = policies.load_policy(PRETRAINED)
    assert loaded.normalizer is not None and loaded.description == str(PRETRAINED / "model.zip")
    env = gym.make(LONG, scenario="deep_stall")
    obs, _ = env.reset(seed=0)
    batch = np.stack([obs, obs])
    predict, norm, _ = resolve_policy(str(PRETRAINED), LONG)
    np.testing.assert_array_equal(loaded(batch), predict(norm(batch)))
    # the normaliser changes the input (else a forgotten normalisation would go unnoticed)
    assert not np.allclose(loaded.normalizer(batch), batch)


def test_cli_replay_of_a_trained_policy_needs_no_agents_package(tmp_path):
    """From a folder that is not the repository root, no agents module is imported."""
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("rerun")
    if not (PRETRAINED / "model.zip").is_file():
        pytest.skip("no pretrained longitudinal policy")
    out = tmp_path / "ep.rrd"
    code = (
        "import json, sys\n"
        "from gtm_gym.cli import main\n"
        f"rc = main(['replay', '--policy', {str(PRETRAINED)!r}, '--env', {LONG!r},"
        f" '--scenario', 'stall', '-o', {str(out)!r}, '--no-view'])\n"
        "print(json.dumps([rc, sorted(m for m in sys.modules"
        " if m.split('.')[0] in ('agents', 'gtm_gym_agents'))]))\n"
    )
    rc, tools = json.loads(_run(code, tmp_path).splitlines()[-1])
    assert rc == 0 and tools == [] and out.stat().st_size > 0


def test_cli_source_has_no_path_hack():
    src = (ROOT / "gtm_gym" / "cli.py").read_text(encoding="utf-8")
    assert "sys.path" not in src.replace("``sys.path``", "")


def test_console_scripts_resolve():
    """Every console script names a callable; gtm_gym_agents is the agents/ folder."""
    tomllib = pytest.importorskip("tomllib")
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert set(scripts) == {"gtm-gym", "gtm-replay", "gtm-train", "gtm-eval", "gtm-oracle"}
    for target in scripts.values():
        module, func = target.split(":")
        assert module.split(".")[0] in ("gtm_gym", "gtm_gym_agents"), target
        if module.startswith("gtm_gym_agents."):
            pytest.importorskip("stable_baselines3")
            module = "agents." + module.split(".", 1)[1]  # the same files, read from the repo
        assert callable(getattr(importlib.import_module(module), func)), target


def test_wheel_layout_has_no_top_level_agents():
    """setup.py ships gtm_gym, all of its subpackages, and agents/ as gtm_gym_agents."""
    import ast

    tree = ast.parse((ROOT / "setup.py").read_text())
    (call,) = [
        n for n in ast.walk(tree) if isinstance(n, ast.Call) and ast.unparse(n.func) == "setup"
    ]
    kw = {k.arg: k.value for k in call.keywords}
    assert ast.literal_eval(kw["package_dir"]) == {"gtm_gym_agents": "agents"}
    from setuptools import find_packages

    ns: dict = {"find_packages": lambda **k: find_packages(str(ROOT), **k)}
    packages = eval(compile(ast.Expression(kw["packages"]), "setup.py", "eval"), ns)
    on_disk = {
        ".".join(p.relative_to(ROOT).parts)
        for p in (ROOT / "gtm_gym").rglob("*")
        if (p / "__init__.py").is_file()
    } | {"gtm_gym"}
    assert set(packages) == on_disk | {"gtm_gym_agents"}
    assert not any(p == "agents" or p.startswith("agents.") for p in packages)


def test_one_version_source():
    """pyproject.toml takes the version from gtm_gym.__version__ (no second copy)."""
    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    attr = project["tool"]["setuptools"]["dynamic"]["version"]["attr"]
    module, name = attr.rsplit(".", 1)
    assert getattr(importlib.import_module(module), name) == gtm_gym.__version__
    assert gtm_gym.__version__.count(".") == 2


def test_only_a_training_load_unpickles_the_saved_learning_rate_schedule():
    """A resumed run saves its learning-rate schedule as an object of the training tools: an
    inference load puts 0 in its place (nothing of the tools imported, the replay test above),
    while a training load (the behaviour clone, whose model is trained on) keeps the saved one."""
    pytest.importorskip("stable_baselines3")
    if not (PRETRAINED / "model.zip").is_file():
        pytest.skip("no pretrained longitudinal policy")
    kept = policies.load_model(PRETRAINED / "model.zip", "ppo", training=True)
    flown = policies.load_model(PRETRAINED / "model.zip", "ppo")
    assert type(kept.learning_rate).__name__ == "PhaseSchedule"
    assert 0.0 < kept.lr_schedule(0.1) <= 3e-4
    assert flown.lr_schedule(0.1) == 0.0 and flown.learning_rate == 0.0
