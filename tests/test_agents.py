"""Training, evaluation, the SB3 adapter and the baseline controller, end to end."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

import gymnasium as gym
from stable_baselines3.common.vec_env import VecMonitor

import gtm_gym  # noqa: F401
from agents import evaluate as ev
from agents import train
from agents.baseline import BaselinePolicy
from gtm_gym.envs.sb3 import SB3VecEnv, make_sb3_vec_env

ROOT = Path(__file__).resolve().parents[1]
LONG = "GTMStallRecoveryLongitudinal-v0"
SMOKE = ROOT / "configs" / "smoke.yaml"
RUN_FILES = (
    "config.yaml",
    "command.txt",
    "model.zip",
    "best_model.zip",
    "vecnormalize.pkl",
    "metrics.csv",
)
# measured on 20 seeds: 20/20 (2026-12); the margin allows for model changes
BASELINE_DEEP_STALL_MIN = 0.85


# --------------------------------------------------------------------------- SB3VecEnv
def test_sb3_vec_env_with_vecmonitor_and_terminal_obs():
    n = 4
    venv = make_sb3_vec_env(LONG, num_envs=n, seed=3)
    assert isinstance(venv, SB3VecEnv)
    assert venv.observation_space.shape == (11,) and venv.action_space.shape == (2,)
    assert venv.venv.autoreset_mode == gym.vector.AutoresetMode.SAME_STEP
    ref = gym.make_vec(
        LONG, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode="same_step"
    )
    mon = VecMonitor(venv)
    obs = mon.reset()
    ref_obs, _ = ref.reset(seed=3)
    np.testing.assert_array_equal(obs, ref_obs)
    rng = np.random.default_rng(0)
    dones_seen = 0
    for _ in range(300):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs, rew, dones, infos = mon.step(a)
        r_obs, r_rew, term, trunc, r_info = ref.step(a)
        assert obs.dtype == np.float32 and rew.dtype == np.float32 and dones.dtype == bool
        np.testing.assert_array_equal(obs, r_obs)
        np.testing.assert_array_equal(dones, term | trunc)
        for i in np.flatnonzero(dones):
            dones_seen += 1
            info = infos[i]
            np.testing.assert_array_equal(info["terminal_observation"], r_info["final_obs"][i])
            assert info["TimeLimit.truncated"] == bool(trunc[i] and not term[i])
            assert "episode" in info and "episode_metrics" in info
            assert info["episode_metrics"]["termination_reason"] == info["termination_reason"]
    assert dones_seen > 0
    assert mon.env_is_wrapped(gym.Wrapper) == [False] * n
    assert venv.get_attr("observation_names", [0, 1])[0][1] == "alpha"
    mon.close()


@pytest.mark.parametrize("mode", ["next_step", "disabled"])
def test_sb3_vec_env_same_transitions_in_every_autoreset_mode(mode):
    """SB3VecEnv over a NEXT_STEP or DISABLED env gives SB3 exactly what it gets over the
    SAME_STEP env make_sb3_vec_env builds (no dummy reset transition, same next episodes)."""
    n, kw = 3, {"max_episode_seconds": 2.0}
    ref = make_sb3_vec_env(LONG, num_envs=n, seed=4, **kw)
    other = SB3VecEnv(
        gym.make_vec(
            LONG, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kw
        )
    )
    other.seed(4)
    np.testing.assert_array_equal(ref.reset(), other.reset())
    rng = np.random.default_rng(2)
    ends = 0
    for _ in range(120):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        (o1, r1, d1, i1), (o2, r2, d2, i2) = ref.step(a), other.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for i in np.flatnonzero(d1):
            ends += 1
            np.testing.assert_array_equal(
                i1[i]["terminal_observation"], i2[i]["terminal_observation"]
            )
            assert i1[i]["TimeLimit.truncated"] == i2[i]["TimeLimit.truncated"]
            assert i1[i]["episode_metrics"]["duration_s"] == i2[i]["episode_metrics"]["duration_s"]
    assert ends >= 2 * n


def test_sb3_vec_env_seed_then_reset_reproduces():
    venv = make_sb3_vec_env(LONG, num_envs=2)
    venv.seed(7)
    a = venv.reset()
    assert all(s is None for s in venv._seeds)
    venv.seed(7)
    np.testing.assert_array_equal(a, venv.reset())
    single = gym.make(LONG).unwrapped
    np.testing.assert_array_equal(a[1], single.reset(seed=8)[0])


# --------------------------------------------------------------------------- training
@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    dirs = {}
    extra = {
        "ppo": ["hyperparams.n_steps=32", "hyperparams.batch_size=64", "hyperparams.n_epochs=2"],
        "sac": [
            "hyperparams.learning_starts=64",
            "hyperparams.buffer_size=2000",
            "hyperparams.batch_size=32",
        ],
        "td3": [
            "hyperparams.learning_starts=64",
            "hyperparams.buffer_size=2000",
            "hyperparams.batch_size=32",
            "hyperparams.action_noise_std=0.1",
        ],
    }
    for algo, sets in extra.items():
        args = [
            "--config",
            str(SMOKE),
            "--out",
            str(out),
            "--set",
            f"algo={algo}",
            "--set",
            f"name=smoke_{algo}",
        ]
        for s in sets:
            args += ["--set", s]
        assert train.main(args) == 0
        (run,) = out.glob(f"smoke_{algo}-*")
        dirs[algo] = run
    return dirs


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_training_writes_run_dir(runs, algo):
    run = runs[algo]
    for name in RUN_FILES:
        assert (run / name).is_file(), name
    rows = train.read_metrics(run / "metrics.csv")
    assert rows and set(train.METRICS_FIELDS) <= set(rows[0])
    assert any(p.name.startswith("events") for p in run.rglob("*"))  # TensorBoard
    res = ev.evaluate(str(run), LONG, "deep_stall", [0, 1])
    assert len(res) == 2 and all("recovered" in m for m in res)


def test_evaluation_is_deterministic(runs):
    a = ev.evaluate(str(runs["ppo"] / "model.zip"), LONG, "stall", [5, 6])
    b = ev.evaluate(str(runs["ppo"] / "model.zip"), LONG, "stall", [5, 6])
    assert a == b or all(
        x["return"] == y["return"] and x["termination_reason"] == y["termination_reason"]
        for x, y in zip(a, b, strict=True)
    )


def test_resume_continues(runs, tmp_path):
    import shutil

    run = tmp_path / "resumed"
    shutil.copytree(runs["ppo"], run)
    first = (run / "command.txt").read_text()
    assert train.main(["--resume", str(run), "--set", "n_timesteps=384"]) == 0
    rows = train.read_metrics(run / "metrics.csv")
    assert int(rows[-1]["timesteps"]) >= 384
    # the run's history: the first command, then the resume's
    assert (run / "command.txt").read_text() == (
        first + f"gtm-train --resume {run} --set n_timesteps=384\n"
    )


def test_a_resume_without_a_best_model_ranks_only_its_own_validations(runs, tmp_path):
    """A clone's folder (or a copied policy's) keeps the earlier run's metrics.csv but not
    its best_model.zip: the resumed run's best is then the best of its own validations, not
    its final model by default because an earlier row that is no longer there ranks higher."""
    import shutil

    pytest.importorskip("rerun")  # recordings/best marks a validation that became the best
    run = tmp_path / "clone_like"
    shutil.copytree(runs["ppo"], run)
    for name in ("best_model.zip", "best_vecnormalize.pkl"):
        (run / name).unlink()
    shutil.rmtree(run / "recordings" / "best", ignore_errors=True)
    rows = train.read_metrics(run / "metrics.csv")
    rows[0].update(success_rate=1.0, mean_altitude_loss=0.0)  # beyond any real validation
    train.write_metrics(run / "metrics.csv", rows)
    assert train.main(["--resume", str(run), "--set", "n_timesteps=384"]) == 0
    assert (run / "best_model.zip").is_file()
    assert (run / "recordings" / "best").is_dir()  # written by a validation of this run


def test_set_log_std_changes_only_the_noise_and_the_resume_goes_on(runs, tmp_path, capsys):
    import shutil

    import torch
    from stable_baselines3 import PPO

    from agents import set_log_std as sls

    run = tmp_path / "quiet"
    shutil.copytree(runs["ppo"], run)
    old = PPO.load(run / "model.zip", device="cpu")
    assert sls.main([str(run), "--log-std", "-4.5", "-3.0"]) == 0
    new = PPO.load(run / "model.zip", device="cpu")
    np.testing.assert_allclose(new.policy.log_std.detach().numpy(), [-4.5, -3.0], rtol=1e-6)
    # every other weight and the step count unchanged
    for (name, a), (_, b) in zip(
        old.policy.state_dict().items(), new.policy.state_dict().items(), strict=True
    ):
        if name != "log_std":
            assert torch.equal(a, b), name
    assert new.num_timesteps == old.num_timesteps
    # refused: a wrong count, a value out of range (named, with the range); the file stays
    before = (run / "model.zip").read_bytes()
    assert sls.main([str(run), "--log-std", "-4.5"]) == 2
    assert "2 action dimensions, got 1" in capsys.readouterr().err
    assert sls.main([str(run), "--log-std", "-4.5", "5"]) == 2
    assert "log_std[1] must be in [-20.0, 2.0], got 5.0" in capsys.readouterr().err
    assert (run / "model.zip").read_bytes() == before
    sac = tmp_path / "sac"
    shutil.copytree(runs["sac"], sac)
    sac_before = (sac / "model.zip").read_bytes()
    assert sls.main([str(sac), "--log-std", "-4.5", "-3.0"]) == 2
    assert "is a sac run; only a PPO policy has a log_std" in capsys.readouterr().err
    assert (sac / "model.zip").read_bytes() == sac_before
    assert train.main(["--resume", str(run), "--set", "n_timesteps=384"]) == 0


def _demo_folder(path: Path, actions: list[list[float]]) -> Path:
    """A gtm-oracle --out folder with one recovered stall start (seed 3) flying ``actions``,
    and one start it did not recover (which cloning must skip)."""
    path.mkdir()
    rows = [
        {"env_id": LONG, "scenario": "stall", "seed": 3, "found": True, "actions": actions},
        {"env_id": LONG, "scenario": "stall", "seed": 4, "found": False, "actions": []},
    ]
    (path / "oracle.json").write_text(json.dumps({"command": "", "results": rows}))
    return path


def test_clone_moves_only_the_actor_towards_the_demonstrations(runs, tmp_path, capsys):
    import torch
    from stable_baselines3 import PPO

    from agents import clone
    from gtm_gym.policies import model_path

    run = runs["ppo"]
    # a target the smoke policy does not fly: a steady 0.3 elevator, the throttle at idle
    demos = _demo_folder(tmp_path / "demos", [[0.3, -1.0]] * 20)
    args = [str(run), "--demos", str(demos), "--epochs", "200", "--lr", "3e-3"]
    args += ["--anchor-episodes", "2", "--batch-size", "8"]
    assert clone.main([*args, "--out", str(tmp_path / "a")]) == 0
    rec = json.loads((tmp_path / "a" / "clone.json").read_text())
    assert rec["n_demo_samples"] == 20 and [s["seed"] for s in rec["starts"]] == [3]
    # 20 samples of one target with 200 passes: the fit error falls by orders of magnitude
    # (a factor of 10 is far inside what it does, and a broken fit does not reach it)
    assert rec["demo_loss_after"] < 0.1 * rec["demo_loss_before"]
    old = PPO.load(model_path(run), device="cpu")  # best_model.zip, as gtm-eval takes it
    new = PPO.load(tmp_path / "a" / "model.zip", device="cpu")
    changed = {
        name
        for (name, a), (_, b) in zip(
            old.policy.state_dict().items(), new.policy.state_dict().items(), strict=True
        )
        if not torch.equal(a, b)
    }
    assert changed and all(
        n.startswith(("mlp_extractor.policy_net", "action_net")) for n in changed
    )
    # the evaluation takes the clone (no stale best_model.zip beside it)
    assert not list((tmp_path / "a").glob("best_*"))
    # same inputs and seed, same clone, byte for byte in its weights
    assert clone.main([*args, "--out", str(tmp_path / "b")]) == 0
    again = PPO.load(tmp_path / "b" / "model.zip", device="cpu")
    for (name, a), (_, b) in zip(
        new.policy.state_dict().items(), again.policy.state_dict().items(), strict=True
    ):
        assert torch.equal(a, b), name
    # a clone of a clone keeps the first one's record (its lineage) under earlier_clones
    first = json.loads((tmp_path / "a" / "clone.json").read_text())
    again_args = [str(tmp_path / "a"), *args[1:4], "1", *args[5:]]
    assert clone.main([*again_args, "--out", str(tmp_path / "d")]) == 0
    second = json.loads((tmp_path / "d" / "clone.json").read_text())
    assert second["earlier_clones"] == [first] and second["run"] == str(tmp_path / "a")
    capsys.readouterr()
    # --report measures only: the policy's own actions against the targets, nothing written
    before_files = sorted(p.name for p in tmp_path.iterdir())
    assert clone.main([str(run), "--demos", str(demos), "--report"]) == 0
    out = capsys.readouterr().out
    assert "20 demonstration steps from 1 starts" in out and "throttle" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == before_files
    with pytest.raises(SystemExit):
        clone.main([str(run), "--demos", str(demos), "--report", "--out", str(tmp_path / "c")])
    capsys.readouterr()
    # refusals name the argument and write nothing
    assert clone.main([*args, "--out", str(tmp_path / "a")]) == 2
    assert "--out" in capsys.readouterr().err
    assert clone.main([*args[:4], "0", "--out", str(tmp_path / "c")]) == 2
    assert "--epochs must be a whole number > 0, got 0" in capsys.readouterr().err
    assert clone.main([str(run), "--demos", str(tmp_path), "--out", str(tmp_path / "c")]) == 2
    assert "has no oracle.json" in capsys.readouterr().err
    assert clone.main([str(runs["sac"]), "--demos", str(demos), "--out", str(tmp_path / "c")]) == 2
    assert "only ppo" in capsys.readouterr().err
    assert clone.main([*args, "--actions", "flaps", "--out", str(tmp_path / "c")]) == 2
    assert "--actions 'flaps' is not one of elevator, throttle" in capsys.readouterr().err
    assert clone.main([*args, "--scenarios", "nose_low", "--out", str(tmp_path / "c")]) == 2
    assert "no recovered start" in capsys.readouterr().err
    (tmp_path / "a" / "clone.json").write_text("{not json")
    assert clone.main([str(tmp_path / "a"), *args[1:], "--out", str(tmp_path / "c")]) == 2
    assert "has an unreadable clone.json" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_clone_moves_a_mean_held_past_a_bound(runs, tmp_path):
    """The case cloning was built for: a throttle mean far past full, where the env's clip
    hides it (and PPO's noise never reaches idle). The loss's slope beyond the bound moves it
    back to the target, and clone.json's saturation share says before and after."""
    import torch
    from stable_baselines3 import PPO

    from agents import clone
    from gtm_gym.policies import model_path

    run = tmp_path / "saturated"
    shutil.copytree(runs["ppo"], run, ignore=shutil.ignore_patterns("best_*"))
    model = PPO.load(model_path(runs["ppo"]), device="cpu")
    with torch.no_grad():
        model.policy.action_net.bias[1] += 5.0  # the throttle mean about +5: full, clipped
    model.save(run / "model.zip")
    demos = _demo_folder(tmp_path / "demos", [[0.3, -0.5]] * 20)
    out = tmp_path / "t"
    args = [str(run), "--demos", str(demos), "--epochs", "200", "--lr", "3e-3", "--out", str(out)]
    assert clone.main([*args, "--anchor-episodes", "0", "--batch-size", "8"]) == 0
    rec = json.loads((out / "clone.json").read_text())
    assert rec["policy_mean_action_before"][1] > 3.0
    assert rec["policy_saturated_before"][1] == 1.0 and rec["policy_saturated_after"][1] == 0.0
    # within 0.05 of the target: a tenth of the distance from idle, a 100th of where it began
    assert abs(rec["policy_mean_action_after"][1] - (-0.5)) < 0.05


def test_clone_of_one_action_keeps_the_others(runs, tmp_path):
    """--actions throttle: the throttle goes to the demonstrations' idle, the elevator keeps
    the policy's own action at the demonstrations' states (it is anchored there)."""
    from agents import clone
    from gtm_gym.policies import load_policy

    run = runs["ppo"]
    demos = _demo_folder(tmp_path / "demos", [[0.3, -0.5]] * 20)
    out = tmp_path / "t"
    args = [str(run), "--demos", str(demos), "--epochs", "200", "--lr", "3e-3", "--out", str(out)]
    assert (
        clone.main([*args, "--anchor-episodes", "0", "--batch-size", "8", "--first-steps", "10"])
        == 0
    )
    # strict JSON (no NaN for the loss of anchors there are none of)
    rec = json.loads((out / "clone.json").read_text(), parse_constant=pytest.fail)
    assert rec["n_demo_samples"] == 10 and rec["actions_cloned"] == ["elevator", "throttle"]
    assert rec["anchor_loss_before"] is None and rec["anchor_loss_after"] is None
    # no state left with the throttle mean past a bound the target (-0.5) is not at (the
    # smoke policy starts inside the box: the next test starts it past full)
    assert rec["policy_saturated_after"][1] == 0.0
    old, new = load_policy(run), load_policy(out)
    samples, _ = clone.demonstrations([demos], run, old.normalizer)
    before = old.model.predict(samples.obs, deterministic=True)[0]
    after = new.model.predict(samples.obs, deterministic=True)[0]
    # the first ten steps fitted: their throttle within 0.05 of the target (a tenth of the
    # distance from idle), while the smoke policy did not fly it
    assert np.abs(after[:10, 1] - (-0.5)).max() < 0.05 < np.abs(before[:10, 1] - (-0.5)).max()
    out2 = tmp_path / "t2"
    args2 = [*args[:-1], str(out2), "--anchor-episodes", "0", "--batch-size", "8"]
    assert clone.main([*args2, "--actions", "throttle"]) == 0
    new2 = load_policy(out2)
    after2 = new2.model.predict(samples.obs, deterministic=True)[0]
    assert np.abs(after2[:, 1] - (-0.5)).max() < 0.05
    # the elevator held at the smoke policy's own, which is not the demonstrations' 0.3
    assert np.abs(after2[:, 0] - before[:, 0]).max() < 0.05
    assert np.abs(before[:, 0] - 0.3).min() > 0.1


def _refused_resume(run, item, capsys) -> str:
    """The one-line error of a resume of ``run`` with ``--set item`` (exit status 2)."""
    with pytest.raises(SystemExit) as e:
        train.main(["--resume", str(run), "--set", "n_timesteps=1024", "--set", item])
    assert e.value.code == 2
    return capsys.readouterr().err


def test_resume_refuses_settings_the_saved_model_cannot_take(runs, tmp_path, capsys):
    import shutil

    run = tmp_path / "resumed"
    shutil.copytree(runs["ppo"], run)
    before = sorted(p.name for p in run.iterdir())
    for item in ("hyperparams.n_epochs=3", "algo=sac", "normalize=false"):
        err = _refused_resume(run, item, capsys)
        assert (
            "cannot change when a run is resumed" in err and item.split(".")[0].split("=")[0] in err
        )
    assert sorted(p.name for p in run.iterdir()) == before  # nothing written


def test_phase_schedule_restarts_the_base_schedule_at_the_resume():
    # resumed at 3/4 of the run: SB3's progress remaining is 0.25 there, 0 at the end
    lin = train.PhaseSchedule(train.linear_schedule(4e-4), 0.25)
    assert lin(0.25) == pytest.approx(4e-4) and lin(0.125) == pytest.approx(2e-4)
    assert lin(0.0) == 0.0 and lin(-0.01) == 0.0 and lin(0.5) == pytest.approx(4e-4)
    assert train.PhaseSchedule(1e-4, 0.25)(0.1) == 1e-4
    with pytest.raises(ValueError, match="start"):
        train.PhaseSchedule(1e-4, 0.0)


def test_resume_with_a_new_learning_rate(runs, tmp_path):
    """``--set hyperparams.learning_rate=...`` on a resume: the continued steps get that
    schedule, from its start value at the resume to 0 at the new n_timesteps; a rate of 0
    leaves the weights as they were (the optimiser uses the new schedule)."""
    import shutil

    from stable_baselines3 import PPO

    def weights(path):
        return [p.detach().clone() for p in PPO.load(path).policy.parameters()]

    before = weights(runs["ppo"] / "model.zip")
    n0 = PPO.load(runs["ppo"] / "model.zip").num_timesteps
    for lr in ("0.0", "lin_1e-3"):
        run = tmp_path / f"resumed_{lr}"
        shutil.copytree(runs["ppo"], run)
        sets = ["--set", "n_timesteps=768", "--set", f"hyperparams.learning_rate={lr}"]
        assert train.main(["--resume", str(run), *sets]) == 0
        model = PPO.load(run / "model.zip")
        assert model.num_timesteps >= 768
        sched = model.learning_rate
        assert isinstance(sched, train.PhaseSchedule)
        assert sched.start == pytest.approx(1.0 - n0 / 768)
        after = weights(run / "model.zip")
        same = all((a == b).all() for a, b in zip(before, after, strict=True))
        if lr == "0.0":
            assert same and model.lr_schedule(sched.start) == 0.0
        else:
            assert not same
            assert model.lr_schedule(sched.start) == pytest.approx(1e-3)  # at the resume
            assert model.lr_schedule(0.5 * sched.start) == pytest.approx(5e-4)
            assert model.lr_schedule(0.0) == 0.0  # at n_timesteps
        got = yaml.safe_load((run / "config.yaml").read_text())["hyperparams"]["learning_rate"]
        assert str(got) == lr


def test_resume_with_a_new_discount(runs, tmp_path, capsys):
    """``--set hyperparams.gamma=...`` (and ``gae_lambda``) on a resume: the loaded model and
    its rollout buffer use the new values (the buffer's returns are built with them), the
    run's config records them; a value outside (0, 1] is refused before anything is written."""
    import shutil

    from stable_baselines3 import PPO

    saved = PPO.load(runs["ppo"] / "model.zip")
    assert (saved.gamma, saved.gae_lambda) != (0.995, 0.9)
    run = tmp_path / "resumed_gamma"
    shutil.copytree(runs["ppo"], run)
    sets = ["--set", "hyperparams.gamma=0.995", "--set", "hyperparams.gae_lambda=0.9"]
    assert train.main(["--resume", str(run), "--set", "n_timesteps=768", *sets]) == 0
    model = PPO.load(run / "model.zip")
    assert model.num_timesteps >= 768
    assert (model.gamma, model.gae_lambda) == (0.995, 0.9)
    assert (model.rollout_buffer.gamma, model.rollout_buffer.gae_lambda) == (0.995, 0.9)
    hp = yaml.safe_load((run / "config.yaml").read_text())["hyperparams"]
    assert (hp["gamma"], hp["gae_lambda"]) == (0.995, 0.9)
    before = sorted(p.name for p in run.iterdir())
    for bad in ("hyperparams.gamma=1.5", "hyperparams.gae_lambda=0", "hyperparams.gamma=x"):
        err = _refused_resume(run, bad, capsys)
        assert bad.split("=")[0] in err and "(0, 1]" in err
    assert sorted(p.name for p in run.iterdir()) == before


def test_resume_uses_the_seed_it_is_given(runs, tmp_path):
    """``--set seed=N`` on a resume seeds the continued training (the envs, torch and the
    action space; it was recorded in config.yaml and ignored: SB3's load reseeded with the
    saved model's seed): two resumes with seed 1 give the same weights, and other weights
    than a resume with the run's own seed."""
    import shutil

    import torch
    from stable_baselines3 import PPO

    weights = {}
    for name, sets in (("own", []), ("one_a", ["--set", "seed=1"]), ("one_b", ["--set", "seed=1"])):
        run = tmp_path / name
        shutil.copytree(runs["ppo"], run)
        assert train.main(["--resume", str(run), "--set", "n_timesteps=384", *sets]) == 0
        model = PPO.load(run / "model.zip")
        weights[name] = torch.cat([p.flatten() for p in model.policy.parameters()])
        assert model.seed == (1 if sets else 0)
    assert torch.equal(weights["one_a"], weights["one_b"])
    assert not torch.equal(weights["one_a"], weights["own"])


def test_best_model_rule_breaks_success_ties_by_altitude_loss():
    # the rule that picks best_model.zip: success first, then the lower mean altitude loss
    rows = [
        {"success_rate": "0.75", "mean_altitude_loss": "30.0"},
        {"success_rate": "0.7875", "mean_altitude_loss": "35.5"},
        {"success_rate": "0.7875", "mean_altitude_loss": "25.0"},
        {"success_rate": "0.7875", "mean_altitude_loss": "25.0"},  # a tie: the first stays
        {"success_rate": "0.7875", "mean_altitude_loss": ""},  # no loss figure: last
    ]
    ranks = [train.validation_rank(r) for r in rows]
    assert max(range(len(rows)), key=lambda i: ranks[i]) == 2
    assert ranks[1] > ranks[0] and ranks[4] < ranks[1]
    assert sorted(ranks) == [ranks[0], ranks[4], ranks[1], ranks[2], ranks[3]]


def test_set_and_schedules():
    cfg = train.apply_set({"a": {"b": 1}}, ["a.b=2.5", "c=[1, 2]", "d.e=lin_1e-3"])
    assert cfg == {"a": {"b": 2.5}, "c": [1, 2], "d": {"e": "lin_1e-3"}}
    hp = train.parse_hyperparams({"learning_rate": "lin_1e-3"}, "ppo", 2)
    assert hp["learning_rate"](0.5) == pytest.approx(5e-4)
    with pytest.raises(ValueError):
        train.parse_hyperparams({"learning_rate": "__import__('os')"}, "ppo", 2)


def test_cli_console_script_smoke(tmp_path):
    """gtm-train via the interpreter in a subprocess (what the console script runs)."""
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "agents.train",
            "--config",
            str(SMOKE),
            "--out",
            str(tmp_path),
            "--set",
            "n_timesteps=64",
            "--set",
            "hyperparams.n_steps=16",
            "--set",
            "hyperparams.batch_size=32",
            "--set",
            "eval.freq=1000",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode == 0, proc.stderr
    (run,) = tmp_path.glob("smoke-*")
    assert "gtm-train" in (run / "command.txt").read_text()


# --------------------------------------------------------------------------- evaluation
def test_corrupt_and_missing_model_give_clear_error(tmp_path, capsys):
    bad = tmp_path / "model.zip"
    bad.write_bytes(np.random.default_rng(0).bytes(4096))
    suite = ROOT / "configs" / "benchmarks" / "longitudinal.yaml"
    assert ev.main(["--policy", str(bad), "--suite", str(suite), "--no-plots"]) == 2
    assert str(bad) in capsys.readouterr().err
    missing = tmp_path / "nope" / "model.zip"
    assert ev.main(["--policy", str(missing), "--suite", str(suite), "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert str(missing) in err and "not found" in err
    with pytest.raises(ev.PolicyLoadError, match="corrupt"):
        ev.evaluate(str(bad), LONG, "stall", [0])


def test_suite_cli_writes_results(tmp_path):
    suite = tmp_path / "suite.yaml"
    suite.write_text(f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: [0, 1]}}\n")
    assert (
        ev.main(
            [
                "--policy",
                "baseline",
                "--suite",
                str(suite),
                "--out",
                str(tmp_path),
                "--map-grid",
                "3",
            ]
        )
        == 0
    )
    for name in ("results.json", "results.md", "trajectories.png", "recoverability_map.png"):
        assert (tmp_path / name).is_file(), name
    # the policy it flew is recorded (make_results reuses a report only for the same policy)
    assert json.loads((tmp_path / "results.json").read_text())["policy_sha256"] == "baseline"


def test_policy_fingerprint_is_of_the_files_loaded(tmp_path):
    """A run folder's fingerprint covers model.zip and vecnormalize.pkl: a policy folder
    and its model.zip path are the same policy; other normalisation, another policy."""
    src = ROOT / "agents" / "pretrained" / "longitudinal"
    pol = tmp_path / "pol"
    pol.mkdir()
    for name in ("model.zip", "vecnormalize.pkl"):
        (pol / name).write_bytes((src / name).read_bytes())
    fp = ev.policy_fingerprint(str(pol))
    assert fp == ev.policy_fingerprint(str(pol / "model.zip")) == ev.policy_sha256(src)
    assert ev.policy_fingerprint(str(pol), normalize=False) != fp
    (pol / "vecnormalize.pkl").write_bytes(b"other")
    assert ev.policy_fingerprint(str(pol)) != fp
    assert ev.policy_fingerprint(str(tmp_path / "missing")) is None


# --------------------------------------------------------------------------- baseline
def test_baseline_recovers_deep_stall():
    res = ev.evaluate("baseline", LONG, "deep_stall", range(20))
    rate = float(np.mean([m["recovered"] for m in res]))
    print(f"baseline longitudinal deep_stall success rate: {rate:.0%}")
    assert rate > 0.5 and rate >= BASELINE_DEEP_STALL_MIN


def test_baseline_interface_and_requires_full_observation():
    env = gym.make("GTMStallRecovery-v0")
    pol = BaselinePolicy(env.unwrapped.observation_names, "full")
    obs, _ = env.reset(seed=0)
    a, state = pol.predict(obs, deterministic=True)
    assert a.shape == (4,) and state is None and a.dtype == np.float32
    batch, _ = pol.predict(np.stack([obs, obs]))
    assert batch.shape == (2, 4)
    sensor = gym.make(LONG, observation="sensor").unwrapped.observation_names
    with pytest.raises(ValueError, match="observation='full'"):
        BaselinePolicy(sensor, "longitudinal")


def test_ctrl_c_saves_and_exits_130(tmp_path):
    """Ctrl-C while learning stops at the next env step, saves model and statistics, exits
    130. The signal is sent once learning has started (its TensorBoard folder exists), with
    deadlines generous enough for a loaded 2-core machine, output to files (a pipe nobody
    reads could fill and block the child)."""
    import signal
    import time

    n_timesteps = 10_000_000
    log_path = tmp_path / "child.log"
    out = tmp_path / "runs"
    with open(log_path, "w") as log:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "agents.train",
                "--config",
                str(SMOKE),
                "--out",
                str(out),
                "--set",
                f"n_timesteps={n_timesteps}",
                "--set",
                "eval.freq=100000000",
            ],
            cwd=ROOT,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        try:
            deadline = time.time() + 600
            started = False
            while time.time() < deadline and proc.poll() is None:
                # the TensorBoard folder is created inside learn(), after the handler knows
                # it is learning: from then on Ctrl-C is a stop request, not an interrupt
                if any(p.name == "tb_1" for p in out.rglob("*")):
                    started = True
                    break
                time.sleep(0.2)
            assert started, log_path.read_text()[-3000:]
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=600)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    err = log_path.read_text()
    assert proc.returncode == 130, err[-3000:]
    assert "interrupted, saving model and statistics" in err
    assert "Traceback" not in err, err[-3000:]
    (run,) = out.glob("smoke-*")
    assert (run / "model.zip").is_file() and (run / "vecnormalize.pkl").is_file()
    steps = ev.load_model(run / "model.zip").num_timesteps
    assert 0 < steps < n_timesteps  # the model of the interrupted run, not a fresh one
    assert not (run / ".lock").exists()


def test_policy_directory_with_model_and_vecnormalize(runs, tmp_path):
    """A shipped policy directory (agents/pretrained/*): model.zip + vecnormalize.pkl only."""
    import shutil

    pol = tmp_path / "policy"
    pol.mkdir()
    shutil.copy(runs["ppo"] / "best_model.zip", pol / "model.zip")
    shutil.copy(runs["ppo"] / "best_vecnormalize.pkl", pol / "vecnormalize.pkl")
    predict, norm, desc = ev.resolve_policy(str(pol), LONG)
    assert norm is not None and desc == str(pol / "model.zip")
    a = ev.evaluate(str(pol), LONG, "stall", [5, 6])
    b = ev.evaluate(str(runs["ppo"]), LONG, "stall", [5, 6])
    assert [m["return"] for m in a] == [m["return"] for m in b]
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ev.PolicyLoadError, match="model.zip"):
        ev.evaluate(str(empty), LONG, "stall", [0])


@pytest.mark.parametrize("variant", ["longitudinal", "full"])
def test_pretrained_policies_load(variant):
    pol = ROOT / "agents" / "pretrained" / variant
    if not (pol / "model.zip").is_file():
        pytest.skip(f"no pretrained {variant} policy")
    assert (pol / "vecnormalize.pkl").is_file()
    env_id = LONG if variant == "longitudinal" else "GTMStallRecovery-v0"
    predict, norm, _ = ev.resolve_policy(str(pol), env_id)
    assert norm is not None
    # an easy start (the stall scenario at its mildest) that the shipped policy recovers: a
    # policy that failed to load its weights or its normalisation would not
    res = ev.evaluate(str(pol), env_id, "stall", [0, 1, 2], env_kwargs={"curriculum": 0.0})
    assert [m["recovered"] for m in res] == [True] * 3, [m["termination_reason"] for m in res]
    assert all(m["altitude_loss_m"] < 150.0 for m in res)


def test_stop_request_defers_only_the_first_signal_while_learning():
    stop = train._StopRequest()
    with pytest.raises(KeyboardInterrupt):
        stop(2, None)  # before learning: interrupt at once, and remembered
    assert stop.requested
    stop = train._StopRequest()
    stop.learning = True
    stop(2, None)  # first Ctrl-C while learning: a request the callback reads
    assert stop.requested
    with pytest.raises(KeyboardInterrupt):
        stop(2, None)  # the second one does not wait


def test_stop_request_keeps_an_interrupt_python_ignores():
    """A Ctrl-C that lands in a weakref callback (importlib's module locks, during the
    imports) is dropped by Python with an "Exception ignored" message: the handler records
    it, the hook keeps it quiet and passes other ignored exceptions on."""
    import gc
    import weakref

    stop = train._StopRequest()
    passed_on = []
    before = sys.unraisablehook
    sys.unraisablehook = stop.quiet_unraisable(lambda u: passed_on.append(u.exc_type))

    class Target:
        pass

    def fail(_ref):
        raise ValueError("not an interrupt")

    try:
        a, b = Target(), Target()
        # the weakrefs must outlive their targets for the callbacks to run
        refs = [weakref.ref(a, lambda _ref: stop(2, None)), weakref.ref(b, fail)]
        del a, b
        gc.collect()
        del refs
    finally:
        sys.unraisablehook = before
    assert stop.requested
    assert passed_on == [ValueError]


def test_summary_and_tables_carry_intervals():
    res = [
        {
            "recovered": i < 30,
            "altitude_loss_m": 20.0 + i,
            "nz_max": 2.0,
            "termination_reason": "success" if i < 30 else "altitude_floor",
        }
        for i in range(50)
    ]
    s = ev.summarize(res)
    assert s["success_rate"] == 0.6
    assert s["success_rate_ci95"] == pytest.approx([0.4618, 0.7239], abs=1e-4)  # Wilson
    lo, hi = s["altitude_loss_mean_ci95_m"]
    assert lo < s["altitude_loss_mean_m"] == 44.5 < hi
    assert ev.summarize(res)["altitude_loss_mean_ci95_m"] == [lo, hi]  # seeded
    md = ev.markdown("p", {"env_id": LONG}, {"nose_low": s})
    assert "| nose_low | 50 | 60% [46, 72] | 44.5 [" in md


def test_evaluation_of_a_minimal_info_config():
    """Validation and gtm-eval read the per-step info: a training config with
    info="minimal" still evaluates (the rollouts use the full info)."""
    res = ev.run_episodes(
        lambda o: np.zeros((len(o), 2)),
        LONG,
        "deep_stall",
        [0, 1],
        {"info": "minimal", "max_episode_seconds": 2.0},
    )
    assert [m["seed"] for m in res] == [0, 1] and all(m["duration_s"] > 0 for m in res)
