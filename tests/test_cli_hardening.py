"""gtm-eval / gtm-train: arguments checked before any episode or run folder (issue 12)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
import yaml

from agents import evaluate as ev

ROOT = Path(__file__).resolve().parents[1]
LONG = "GTMStallRecoveryLongitudinal-v0"
SMOKE = ROOT / "configs" / "smoke.yaml"


def _suite(tmp_path: Path, env_id: str = LONG, scenarios: str = "stall: {seeds: [0]}") -> Path:
    p = tmp_path / "suite.yaml"
    p.write_text(f"env_id: {env_id}\nscenarios:\n  {scenarios}\n")
    return p


def _one_line_error(capsys, *needles: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for n in needles:
        assert n in err, err
    return err


# --------------------------------------------------------------------------- --env-kwargs
def test_parse_env_kwargs_reads_yaml_values_and_dotted_keys():
    got = ev.parse_env_kwargs(
        [
            "aero=seed",
            "failure.nz_max=3",
            "success={hold_s: 2}",
            "scenario=stall",
            "reward_weights={}",
        ]
    )
    assert got == {
        "aero": "seed",
        "failure": {"nz_max": 3},
        "success": {"hold_s": 2},
        "scenario": "stall",
        "reward_weights": {},
    }
    assert ev.merge_env_kwargs({"failure": {"nz_min": -1.0}, "aero": "x"}, got)["failure"] == {
        "nz_min": -1.0,
        "nz_max": 3,
    }
    for bad in ("noequals", "=3", "a=[1"):
        with pytest.raises(ev.EnvArgumentError, match="env-kwargs"):
            ev.parse_env_kwargs([bad])


def test_gtm_eval_env_kwargs_are_used_and_recorded(tmp_path):
    out = tmp_path / "out"
    args = [
        "--policy",
        "baseline",
        "--suite",
        str(_suite(tmp_path)),
        "--out",
        str(out),
        "--no-plots",
        "--record",
        "0",
        "--env-kwargs",
        "failure.nz_max=3.0",
        "max_episode_seconds=5",
    ]
    assert ev.main(args) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["env_kwargs"] == {"failure": {"nz_max": 3.0}, "max_episode_seconds": 5}
    assert res["episodes"]["stall"][0]["duration_s"] <= 5.0 + 1e-9
    assert "nz_max" in (out / "results.md").read_text()


@pytest.mark.parametrize(
    ("item", "needle"),
    [
        ("bogus=1", "bogus"),
        ("failure.nz_max=100", "failure.nz_max"),
        ("aero=nope", "nope"),
        ("agent_hz=fast", "agent_hz"),
    ],
)
def test_gtm_eval_bad_env_kwargs_fail_before_any_episode(tmp_path, capsys, item, needle):
    out = tmp_path / "out"
    args = [
        "--policy",
        "baseline",
        "--suite",
        str(_suite(tmp_path)),
        "--out",
        str(out),
        "--no-plots",
        "--record",
        "0",
        "--env-kwargs",
        item,
    ]
    assert ev.main(args) == 2
    _one_line_error(capsys, needle)
    assert not out.exists()


def test_gtm_train_bad_env_kwargs_leave_no_run_folder(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from agents import train

    with pytest.raises(SystemExit) as e:
        train.main(["--config", str(SMOKE), "--out", str(tmp_path), "--env-kwargs", "bogus=1"])
    assert e.value.code == 2
    _one_line_error(capsys, "bogus")
    assert list(tmp_path.iterdir()) == []


def test_gtm_train_env_kwargs_recorded_in_run_config(tmp_path):
    pytest.importorskip("stable_baselines3")
    from agents import train

    args = [
        "--config",
        str(SMOKE),
        "--out",
        str(tmp_path),
        "--set",
        "n_timesteps=32",
        "--set",
        "hyperparams.n_steps=8",
        "--set",
        "hyperparams.batch_size=16",
        "--set",
        "eval.freq=100000",
        "--set",
        "eval.record=0",
        "--env-kwargs",
        "scenario=stall",
        "failure.nz_max=3.0",
    ]
    assert train.main(args) == 0
    (run,) = tmp_path.glob("smoke-*")
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    assert cfg["env_kwargs"] == {"scenario": "stall", "failure": {"nz_max": 3.0}}


# --------------------------------------------------------------------------- gtm-eval
PRETRAINED = ROOT / "agents" / "pretrained"


@pytest.fixture()
def no_episodes(monkeypatch):
    """Fails the test if gtm-eval runs an episode."""
    ran: list[str] = []
    monkeypatch.setattr(ev, "run_episodes", lambda *a, **k: ran.append("episode") or [])
    return ran


@pytest.mark.parametrize(
    ("suite_text", "extra", "needle"),
    [
        ("env_id: GTMStallRecovery-v9\nscenarios:\n  stall: {seeds: [0]}\n", [], "unknown env id"),
        (f"env_id: {LONG}\nscenarios:\n  nope: {{seeds: [0]}}\n", [], "nope"),
        (f"env_id: {LONG}\nscenarios:\n  spiral: {{seeds: [0]}}\n", [], "spiral"),
        (f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: [-1]}}\n", [], "seeds"),
        (f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: [0.5]}}\n", [], "seeds"),
        (f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: 3}}\n", [], "seeds"),
        (f"env_id: {LONG}\nscenarios:\n  stall: {{n_episodes: 0}}\n", [], "n_episodes"),
        (f"env_id: {LONG}\nscenarios:\n  stall: {{n_episodes: -2}}\n", [], "n_episodes"),
        (f"env_id: {LONG}\nscenarios:\n  stall: {{seed_start: -5}}\n", [], "seed_start"),
        (f"env_id: {LONG}\nscenarios: {{}}\n", [], "scenarios"),
        (
            f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: [0]}}\n",
            ["--map-grid", "-1"],
            "--map-grid",
        ),
        (
            f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: [0]}}\n",
            ["--scenarios", "stall,spin"],
            "--scenarios spin not in the suite; it has: stall",
        ),
        (
            f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: [0]}}\n",
            ["--scenarios", " , "],
            "--scenarios is empty",
        ),
    ],
)
def test_gtm_eval_bad_suite_or_arguments_exit_2_before_any_episode(
    tmp_path, capsys, no_episodes, suite_text, extra, needle
):
    suite = tmp_path / "suite.yaml"
    suite.write_text(suite_text)
    out = tmp_path / "out"
    args = [
        "--policy",
        "baseline",
        "--suite",
        str(suite),
        "--out",
        str(out),
        "--no-plots",
        "--record",
        "0",
        *extra,
    ]
    assert ev.main(args) == 2
    _one_line_error(capsys, needle)
    assert not no_episodes and not out.exists()


def test_gtm_eval_scenarios_runs_only_the_named_scenarios_in_suite_order(tmp_path, monkeypatch):
    ran: list[str] = []
    monkeypatch.setattr(ev, "run_episodes", lambda p, e, name, *a, **k: ran.append(name) or [])
    suite = _suite(
        tmp_path,
        scenarios="stall: {seeds: [0]}\n  nose_low: {seeds: [0]}\n  deep_stall: {seeds: [0]}",
    )
    args = [
        "--policy",
        "baseline",
        "--suite",
        str(suite),
        "--no-plots",
        "--record",
        "0",
        "--scenarios",
        "deep_stall,stall",
    ]
    assert ev.main(args) == 0
    assert ran == ["stall", "deep_stall"]


def test_variant_of_reads_the_registered_class_not_the_id():
    import gymnasium as gym

    assert ev.variant_of(LONG) == "longitudinal"
    assert ev.variant_of("GTMStallRecovery-v0") == "full"
    with pytest.raises(ev.EnvArgumentError, match="unknown env id"):
        ev.variant_of("GTMStallRecoveryLongitudinal-v9")
    with pytest.raises(ev.EnvArgumentError, match="not a gtm_gym env"):
        ev.variant_of("Pendulum-v1")
    # an id that says "Longitudinal" but runs the 6-DoF class: the class decides
    gym.register(
        "MyLongitudinalLooking-v0", entry_point=gym.spec("GTMStallRecovery-v0").entry_point
    )
    try:
        assert ev.variant_of("MyLongitudinalLooking-v0") == "full"
    finally:
        del gym.registry["MyLongitudinalLooking-v0"]


def test_gtm_eval_unwritable_out_is_found_before_the_episodes(tmp_path, capsys, no_episodes):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    args = [
        "--policy",
        "baseline",
        "--suite",
        str(_suite(tmp_path)),
        "--out",
        str(blocker / "sub"),
        "--no-plots",
        "--record",
        "0",
    ]
    assert ev.main(args) == 2
    _one_line_error(capsys, "--out", str(blocker / "sub"))
    assert not no_episodes


@pytest.fixture()
def long_policy(tmp_path):
    """A copy of the shipped longitudinal model.zip alone in a folder."""
    pytest.importorskip("stable_baselines3")
    import shutil

    if not (PRETRAINED / "longitudinal" / "model.zip").is_file():
        pytest.skip("no pretrained longitudinal policy")
    pol = tmp_path / "policy"
    pol.mkdir()
    shutil.copy(PRETRAINED / "longitudinal" / "model.zip", pol / "model.zip")
    return pol


def test_gtm_eval_refuses_a_policy_without_vecnormalize_unless_told(long_policy, tmp_path, capsys):
    args = [
        "--policy",
        str(long_policy),
        "--suite",
        str(_suite(tmp_path)),
        "--no-plots",
        "--record",
        "0",
        "--env-kwargs",
        "max_episode_seconds=1",
    ]
    assert ev.main(args) == 2
    _one_line_error(capsys, "vecnormalize.pkl", "--no-normalize")
    assert ev.main([*args, "--no-normalize"]) == 0
    # a run trained without normalisation says so in its config: no flag needed
    (long_policy / "config.yaml").write_text(f"env_id: {LONG}\nalgo: ppo\nnormalize: false\n")
    assert ev.main(args) == 0


def test_gtm_eval_refuses_a_policy_of_the_other_variant(long_policy, tmp_path, capsys, no_episodes):
    import shutil

    shutil.copy(PRETRAINED / "longitudinal" / "config.yaml", long_policy / "config.yaml")
    shutil.copy(PRETRAINED / "longitudinal" / "vecnormalize.pkl", long_policy)
    full = _suite(tmp_path, env_id="GTMStallRecovery-v0")
    args = ["--policy", str(long_policy), "--suite", str(full), "--no-plots", "--record", "0"]
    assert ev.main(args) == 2
    _one_line_error(capsys, "(11,)", "(18,)", LONG)
    if (PRETRAINED / "full" / "model.zip").is_file():  # and a 6-DoF policy on a longitudinal one
        args = [
            "--policy",
            str(PRETRAINED / "full"),
            "--suite",
            str(_suite(tmp_path)),
            "--no-plots",
            "--record",
            "0",
        ]
        assert ev.main(args) == 2
        _one_line_error(capsys, "(18,)", "(11,)")
    assert not no_episodes


def test_gtm_eval_refuses_a_vecnormalize_of_other_shape(long_policy, tmp_path, capsys, no_episodes):
    import shutil

    if not (PRETRAINED / "full" / "vecnormalize.pkl").is_file():
        pytest.skip("no pretrained full policy")
    shutil.copy(PRETRAINED / "full" / "vecnormalize.pkl", long_policy / "vecnormalize.pkl")
    args = [
        "--policy",
        str(long_policy),
        "--suite",
        str(_suite(tmp_path)),
        "--no-plots",
        "--record",
        "0",
    ]
    assert ev.main(args) == 2
    _one_line_error(capsys, "vecnormalize.pkl", "(18,)", "(11,)")
    assert not no_episodes


@pytest.mark.parametrize(
    ("config_text", "needle"),
    [
        ("algo: [ppo\n", "cannot be read"),
        ("- ppo\n", "mapping"),
        ("algo: dqn\n", "algo"),
        (b"algo: ppo \xff\xfe\n", "cannot be read"),
    ],
)
def test_gtm_eval_refuses_an_invalid_config_beside_the_model(
    long_policy, tmp_path, capsys, no_episodes, config_text, needle
):
    cfg = long_policy / "config.yaml"
    if isinstance(config_text, bytes):
        cfg.write_bytes(config_text)
    else:
        cfg.write_text(config_text)
    args = [
        "--policy",
        str(long_policy),
        "--suite",
        str(_suite(tmp_path)),
        "--no-plots",
        "--record",
        "0",
        "--no-normalize",
    ]
    assert ev.main(args) == 2
    _one_line_error(capsys, "config.yaml", needle)
    assert not no_episodes


# --------------------------------------------------------------------------- gtm-train
def _train_exit(args) -> int:
    """gtm-train's exit status for a user error (``fail`` raises SystemExit(2))."""
    pytest.importorskip("stable_baselines3")
    from agents import train

    with pytest.raises(SystemExit) as e:
        train.main(args)
    return e.value.code


@pytest.mark.parametrize(
    ("config_text", "sets", "needle"),
    [
        (None, [], "does not exist"),
        ("algo: [ppo\n", [], "not valid YAML"),
        (b"algo: ppo \xff\n", [], "UTF-8"),
        ("- a list\n", [], "mapping"),
        ("n_timesteps: 100\nbogus_key: 1\n", [], "bogus_key"),
        ("n_timesteps: 100\n", ["n_envs=[1"], "--set"),
        ("n_timesteps: 100\n", ["n_envs=-3"], "n_envs"),
        ("n_timesteps: 100\n", ["n_timesteps=1e3.5"], "n_timesteps"),
        ("n_timesteps: 100\n", ["algo=dqn"], "algo"),
        ("n_timesteps: 100\n", ["eval.freq=0"], "eval.freq"),
        ("n_timesteps: 100\n", ["name=../elsewhere"], "name"),
        ("n_timesteps: 100\n", ["hyperparams.learning_rate=exp_1"], "learning_rate"),
        ("n_timesteps: 100\n", ["hyperparams.learning_rate=lin_x"], "learning_rate"),
        ("n_timesteps: 100\n", ["hyperparams.bogus=1"], "bogus"),
        ("n_timesteps: 100\nn_envs: 2\n", ["hyperparams.batch_size=1"], "batch_size"),
    ],
)
def test_gtm_train_bad_config_or_set_exit_2_and_leave_no_run_folder(
    tmp_path, capsys, config_text, sets, needle
):
    cfg = tmp_path / "cfg.yaml"
    if isinstance(config_text, bytes):
        cfg.write_bytes(config_text)
    elif config_text is not None:
        cfg.write_text(config_text)
    out = tmp_path / "runs"
    args = ["--config", str(cfg), "--out", str(out)]
    for item in sets:
        args += ["--set", item]
    assert _train_exit(args) == 2
    _one_line_error(capsys, needle)
    assert not out.exists() or list(out.iterdir()) == []
    assert not (tmp_path / "elsewhere").exists()


def test_gtm_train_unwritable_out_and_missing_resume(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert _train_exit(["--config", str(SMOKE), "--out", str(blocker / "runs")]) == 2
    _one_line_error(capsys, "--out", str(blocker / "runs"))
    assert _train_exit(["--resume", str(tmp_path / "nope")]) == 2
    _one_line_error(capsys, "no such run folder")
    empty = tmp_path / "empty_run"
    empty.mkdir()
    assert _train_exit(["--resume", str(empty)]) == 2
    _one_line_error(capsys, "config.yaml", "does not exist")
    (empty / "config.yaml").write_text(SMOKE.read_text())
    assert _train_exit(["--resume", str(empty)]) == 2  # stopped before its first checkpoint
    _one_line_error(capsys, "no model.zip")
    assert sorted(p.name for p in empty.iterdir()) == ["config.yaml"]
    (empty / "model.zip").write_bytes(b"not a zip")
    assert _train_exit(["--resume", str(empty)]) == 2
    _one_line_error(capsys, "vecnormalize.pkl")
    vn = PRETRAINED / "longitudinal" / "vecnormalize.pkl"
    if vn.is_file():
        (empty / "vecnormalize.pkl").write_bytes(vn.read_bytes())
        assert _train_exit(["--resume", str(empty)]) == 2
        _one_line_error(capsys, "cannot resume", "model.zip")
    assert not (empty / ".lock").exists()


def test_gtm_train_refuses_a_run_folder_locked_by_a_live_trainer(tmp_path, capsys):
    import subprocess
    import sys

    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"placeholder: refused before it is read")
    (run / "config.yaml").write_text(SMOKE.read_text())
    holder = (
        "import fcntl, os, sys, time\n"
        f"fd = os.open({str(run / '.lock')!r}, os.O_RDWR | os.O_CREAT)\n"
        "fcntl.flock(fd, fcntl.LOCK_EX)\n"
        "os.write(fd, f'{os.getpid()}\\n'.encode())\n"
        "print('locked', flush=True)\n"
        "time.sleep(120)\n"
    )
    other = subprocess.Popen([sys.executable, "-c", holder], stdout=subprocess.PIPE, text=True)
    try:
        assert other.stdout.readline().strip() == "locked"
        assert _train_exit(["--resume", str(run)]) == 2
        _one_line_error(capsys, "in use", str(other.pid))
        assert (run / ".lock").read_text() == f"{other.pid}\n"  # not taken from a live trainer
    finally:
        other.kill()
        other.wait()
        other.stdout.close()


def test_run_lock_takes_over_the_lock_of_a_dead_trainer(tmp_path):
    pytest.importorskip("stable_baselines3")
    import subprocess
    import sys

    from agents import train

    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    (tmp_path / ".lock").write_text(dead.stdout)  # left by a trainer killed with SIGKILL
    lock = train.RunLock(tmp_path)
    lock.acquire()
    assert (tmp_path / ".lock").read_text() == f"{os.getpid()}\n"
    with pytest.raises(SystemExit):  # while held, a second one is refused
        train.RunLock(tmp_path).acquire()
    lock.release()
    assert not (tmp_path / ".lock").exists()
    train.RunLock(tmp_path).acquire()  # and free again once released


def _child_env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}


def test_gtm_train_sigkilled_run_resumes_from_its_checkpoint_without_catch_up(tmp_path):
    """A run killed with SIGKILL after its validations resumes from the checkpoint of the
    last one (model.zip and vecnormalize.pkl, atomic), taking over its stale lock; the
    resumed run validates on the eval.freq grid only, no burst of the validations it missed
    (the old callback re-ran every one of them back to back)."""
    pytest.importorskip("stable_baselines3")
    import signal
    import subprocess
    import sys
    import time

    from agents import train

    freq = 64  # 4 envs: a multiple of 4, so validations fall exactly on multiples of freq
    log = open(tmp_path / "child.log", "w")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "agents.train",
            "--config",
            str(SMOKE),
            "--out",
            str(tmp_path),
            "--set",
            "n_timesteps=100000000",
            "--set",
            f"eval.freq={freq}",
            "--set",
            "eval.record=0",
            "--set",
            "eval.n_episodes=1",
            "--set",
            "hyperparams.n_steps=16",
            "--set",
            "hyperparams.batch_size=32",
        ],
        cwd=ROOT,
        env=_child_env(),
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    try:
        deadline = time.time() + 600  # the child's imports alone take ~30 s on a loaded CI box
        run = None
        while time.time() < deadline and proc.poll() is None:
            runs = list(tmp_path.glob("smoke-*"))
            if runs and len(train.read_metrics(runs[0] / "metrics.csv")) >= 3:
                run = runs[0]
                break
            time.sleep(0.2)
        assert run is not None, (tmp_path / "child.log").read_text()[-2000:]
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        log.close()
    assert (run / "model.zip").is_file() and (run / "vecnormalize.pkl").is_file()
    assert (run / ".lock").read_text() == f"{proc.pid}\n"  # left behind by the kill
    done = ev.load_model(run / "model.zip").num_timesteps
    assert done >= freq and done % freq == 0  # the checkpoint of a validation
    kept = [int(r["timesteps"]) for r in train.read_metrics(run / "metrics.csv")]
    target = done + 4 * freq + 8
    assert train.main(["--resume", str(run), "--set", f"n_timesteps={target}"]) == 0
    steps = [int(r["timesteps"]) for r in train.read_metrics(run / "metrics.csv")]
    assert steps[: len([s for s in kept if s <= done])] == [s for s in kept if s <= done]
    new = steps[len([s for s in kept if s <= done]) :]
    final = ev.load_model(run / "model.zip").num_timesteps
    assert final >= target
    # one validation per multiple of freq after the checkpoint, and the final point
    assert new == sorted({*range(done + freq, final + 1, freq), final}), (done, final, new)
    assert not (run / ".lock").exists()


def _wait_for_mapped(proc, needle: str, timeout_s: float) -> bool:
    """Whether ``proc`` maps a shared object whose path holds ``needle`` (Linux /proc)."""
    import time

    deadline = time.time() + timeout_s
    while time.time() < deadline and proc.poll() is None:
        try:
            if needle in Path(f"/proc/{proc.pid}/maps").read_text():
                return True
        except OSError:
            pass
        time.sleep(0.02)
    return False


def test_gtm_train_ctrl_c_while_starting_exits_130_in_one_line(tmp_path):
    """Ctrl-C during the first seconds (the imports of numba kernels, torch, SB3) exits 130
    with one line and leaves no run folder (was a KeyboardInterrupt traceback)."""
    pytest.importorskip("stable_baselines3")
    import signal
    import subprocess
    import sys

    if not Path("/proc/self/maps").is_file():
        pytest.skip("needs /proc/<pid>/maps to see the child's imports")
    out = tmp_path / "runs"
    proc = subprocess.Popen(
        [sys.executable, "-m", "agents.train", "--config", str(SMOKE), "--out", str(out)],
        cwd=ROOT,
        env=_child_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # numba is loaded by gtm_gym, imported by main() after it installs its handler
        assert _wait_for_mapped(proc, "/numba/", 300), "the child never imported numba"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err
    assert err.strip() == "gtm-train: interrupted before training started; nothing saved", err
    assert not out.exists() or list(out.iterdir()) == []
