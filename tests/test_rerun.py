"""RerunRecorder: read the written .rrd back with rerun's own reader and compare."""

from __future__ import annotations

import math
import os

import gymnasium as gym
import numpy as np
import pytest

rr = pytest.importorskip("rerun", reason="rerun-sdk is not installed (pip install gtm-gym[rerun])")
from rerun.chunk import RrdReader  # noqa: E402

import gtm_gym  # noqa: E402,F401
from gtm_gym.cli import main  # noqa: E402
from gtm_gym.envs.layout import G  # noqa: E402
from gtm_gym.rerun import RerunRecorder, VectorRerunRecorder, pose_from_g  # noqa: E402
from gtm_gym.rerun.scene import velocity_from_g  # noqa: E402


def _run(env, seed=3, scenario="stall", steps=60):
    obs, info = env.reset(seed=seed, options={"scenario": scenario})
    rng = np.random.default_rng(seed)
    traj = {"obs": [obs], "flight": [info["flight"]], "rew": []}
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-0.3, 0.3, env.action_space.shape))
        traj["obs"].append(obs)
        traj["flight"].append(info["flight"])
        traj["rew"].append(r)
        if term or trunc:
            break
    return traj


def _chunks(path):
    out: dict[str, list] = {}
    for ch in RrdReader(str(path)).stream().to_chunks():
        out.setdefault(ch.entity_path, []).append(ch)
    return out


def _series(chunks, path):
    rows, times = [], []
    for ch in chunks[path]:
        if ch.is_static:
            continue
        rb = ch.to_record_batch()
        rows += rb.column("Scalars:scalars").to_pylist()
        times += rb.column("sim_time").cast("int64").to_pylist()  # ns
    return np.array(rows, dtype=np.float64), times


@pytest.fixture
def recorded(tmp_path):
    env = RerunRecorder(gym.make("GTMStallRecovery-v0"), tmp_path, strict=True)
    traj = _run(env)
    env.close()  # writes an unfinished episode too
    return traj, env.written[-1]


def test_file_name_and_entities(recorded, tmp_path):
    traj, path = recorded
    assert path == tmp_path / "episode_0000.rrd"
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]
    chunks = _chunks(path)
    for entity in (
        "/world",
        "/world/ground",
        "/world/path",
        "/world/aircraft",
        "/world/aircraft/body",
        "/world/velocity",
        "/plots/airspeed",
        "/plots/angles",
        "/plots/rates",
        "/plots/altitude",
        "/plots/load_factor",
        "/plots/surfaces",
        "/plots/thrust",
        "/plots/reward_terms",
        "/plots/reward",
        "/episode/scenario",
        "/episode/termination",
        "/episode/metrics",
    ):
        assert entity in chunks, entity
    n = len(traj["flight"])
    alt, _ = _series(chunks, "/plots/altitude")
    assert alt.shape == (n, 1)  # reset row + one per step
    rew, _ = _series(chunks, "/plots/reward")
    assert rew.shape == (n - 1, 1)


def test_values_equal_trajectory(recorded):
    traj, path = recorded
    chunks = _chunks(path)
    alt, times = _series(chunks, "/plots/altitude")
    np.testing.assert_array_equal(alt[:, 0], [f["altitude_m"] for f in traj["flight"]])
    ang, _ = _series(chunks, "/plots/angles")
    np.testing.assert_allclose(
        ang[:, 0], np.degrees([f["alpha_rad"] for f in traj["flight"]]), rtol=1e-12
    )
    rew, _ = _series(chunks, "/plots/reward")
    np.testing.assert_array_equal(rew[:, 0], traj["rew"])
    tr = [c for c in chunks["/world/aircraft"] if not c.is_static][0].to_record_batch()
    pos = np.array(tr.column("Transform3D:translation").to_pylist()).reshape(-1, 3)
    np.testing.assert_allclose(pos[:, 2], [f["altitude_m"] for f in traj["flight"]], rtol=1e-6)
    assert len(times) == len(traj["flight"])


def test_recorder_does_not_change_trajectory(tmp_path):
    a = _run(gym.make("GTMStallRecovery-v0"))
    b = _run(RerunRecorder(gym.make("GTMStallRecovery-v0"), tmp_path))
    np.testing.assert_array_equal(np.array(a["obs"]), np.array(b["obs"]))
    assert a["rew"] == b["rew"]


def test_pose_conventions():
    g = np.zeros((3, G.N))
    g[:, G.V] = 30.0
    g[1, G.PSI] = math.pi / 2  # heading east -> view -y
    g[2, G.THETA] = 0.3  # nose up
    _, q = pose_from_g(g)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)

    def rot(qxyzw, v):
        x, y, z, w = qxyzw
        u = np.array([x, y, z])
        return v + 2 * np.cross(u, np.cross(u, v) + w * v)

    np.testing.assert_allclose(rot(q[0], np.array([0, 0, 1.0])), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(rot(q[1], np.array([1.0, 0, 0])), [0, -1, 0], atol=1e-12)
    nose = rot(q[2], np.array([1.0, 0, 0]))
    assert nose[2] == pytest.approx(math.sin(0.3))
    np.testing.assert_allclose(velocity_from_g(g)[1], [0, -30, 0], atol=1e-12)


def test_episode_selection_and_single_file(tmp_path):
    env = RerunRecorder(gym.make("GTMStallRecovery-v0"), tmp_path, episodes=[1])
    for k in range(3):
        _run(env, seed=k, steps=5)
    env.close()
    assert [p.name for p in env.written] == ["episode_0001.rrd"]
    out = tmp_path / "one.rrd"
    env = RerunRecorder(gym.make("GTMStallRecovery-v0"), out)
    _run(env, steps=5)
    env.close()
    assert env.written == [out] and out.is_file()
    with pytest.raises(ValueError, match="one episode"):
        RerunRecorder(gym.make("GTMStallRecovery-v0"), out, episodes=[0, 1])


def test_unwritable_path_is_a_clear_error(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(PermissionError, match="cannot write recordings"):
        RerunRecorder(gym.make("GTMStallRecovery-v0"), blocker / "sub")


def test_longitudinal_env(tmp_path):
    env = RerunRecorder(gym.make("GTMStallRecoveryLongitudinal-v0"), tmp_path, strict=True)
    traj = _run(env, steps=20)
    env.close()
    surf, _ = _series(_chunks(env.written[0]), "/plots/surfaces")
    assert surf.shape == (len(traj["flight"]) - 1, 2)


def test_replay_cli_without_display(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    out = tmp_path / "r.rrd"
    assert (
        main(
            [
                "replay",
                "--policy",
                "idle",
                "--scenario",
                "deep_stall",
                "--seed",
                "3",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    assert out.is_file() and "/world/aircraft" in _chunks(out)
    capsys.readouterr()
    assert main(["replay", str(out)]) == 0
    msg = capsys.readouterr().out
    assert f"rerun {out}" in msg and "display" in msg
    assert main(["replay", str(tmp_path / "missing.rrd")]) == 2


def test_background_writes(tmp_path):
    env = RerunRecorder(gym.make("GTMStallRecovery-v0"), tmp_path, background=True, strict=True)
    for k in range(2):
        _run(env, seed=k, steps=5)
    env.close()
    assert [p.name for p in env.written] == ["episode_0000.rrd", "episode_0001.rrd"]
    assert all("/plots/altitude" in _chunks(p) for p in env.written)


def _contents(path) -> dict:
    """Every entity's columns (without row ids), in file order, for comparing recordings."""
    out: dict = {}
    for ch in RrdReader(str(path)).stream().to_chunks():
        rb = ch.to_record_batch()
        cols = {}
        for name in rb.schema.names:
            if not name.startswith("rerun."):
                col = rb.column(name)
                if str(col.type).startswith("duration"):  # sim_time, ns
                    col = col.cast("int64")
                cols[name] = col.to_pylist()
        out.setdefault((ch.entity_path, ch.is_static), []).append(cols)
    return out


def test_files_are_self_contained_and_distinct(tmp_path):
    env = RerunRecorder(gym.make("GTMStallRecovery-v0"), tmp_path, strict=True)
    for k in range(2):
        _run(env, seed=k, steps=30)
    env.close()
    ids = set()
    for path in env.written:
        reader = RrdReader(str(path))
        assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
        ids.add(reader.recordings()[0].recording_id)
        assert "/world/aircraft/body" in _chunks(path)  # the cached static chunks
        assert reader.store().summary()  # the footer's manifest is valid (random access)
    assert len(ids) == 2  # two files never merge into one recording in the viewer


def test_blueprint_once_per_directory(tmp_path):
    env = RerunRecorder(
        gym.make("GTMStallRecovery-v0"), tmp_path, strict=True, blueprint="directory"
    )
    _run(env, steps=10)
    env.close()
    assert env.blueprint_path == tmp_path / "gtm_gym_full.rbl"
    assert len(RrdReader(str(env.blueprint_path)).blueprints()) == 1
    assert not RrdReader(str(env.written[0])).blueprints()
    assert "/plots/altitude" in _chunks(env.written[0])
    with pytest.raises(ValueError, match="blueprint"):
        RerunRecorder(gym.make("GTMStallRecovery-v0"), tmp_path, blueprint="bogus")


@pytest.mark.parametrize("mode", ["same_step", "next_step"])
def test_vector_recording_equals_single(tmp_path, mode):
    """Env i of a vector env reset with seed s records the same files as a single env, s + i."""
    n, seed, n_steps, kwargs = 3, 10, 150, {"max_episode_seconds": 3.0}
    venv = gym.make_vec(
        "GTMStallRecovery-v0",
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode=mode,
        **kwargs,
    )
    vdir = tmp_path / "vec"
    venv = VectorRerunRecorder(venv, vdir, indices=[0, 2], strict=True)
    venv.reset(seed=seed)
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, size=(n_steps, *venv.action_space.shape)).astype(np.float32)
    for a in actions:
        venv.step(a)
    venv.close()
    for i in (0, 2):
        sdir = tmp_path / f"single_{i}"
        env = RerunRecorder(gym.make("GTMStallRecovery-v0", **kwargs), sdir, strict=True)
        env.reset(seed=seed + i)
        restart = False
        for a in actions[:, i]:
            if restart:  # NEXT_STEP: the vector env's step after an end is the reset
                env.reset()
                restart = False
                continue
            *_, term, trunc, _ = env.step(a)
            if term or trunc:
                if mode == "same_step":
                    env.reset()
                else:
                    restart = True
        env.close()
        vfiles = sorted(p.name for p in vdir.glob(f"env_{i:03d}_episode_*.rrd"))
        sfiles = sorted(p.name for p in sdir.glob("episode_*.rrd"))
        assert len(vfiles) == len(sfiles) >= 3  # the autoreset was exercised
        for vname, sname in zip(vfiles, sfiles, strict=True):
            assert vname == f"env_{i:03d}_{sname}"
            v, s = _contents(vdir / vname), _contents(sdir / sname)
            assert v.keys() == s.keys()
            for key in v:
                if key == ("/episode/scenario", True):  # names the env index
                    vt, st = (x[key][0]["TextDocument:text"][0][0] for x in (v, s))
                    assert vt.split("\n")[0] == st.split("\n")[0]  # the scenario
                    assert vt.split("```json")[1] == st.split("```json")[1]  # initial condition
                    continue
                assert v[key] == s[key], (vname, key)
    assert not list(vdir.glob("env_001_*"))


def test_vector_recorder_selection_and_errors(tmp_path):
    venv = gym.make_vec("GTMStallRecovery-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="indices"):
        VectorRerunRecorder(venv, tmp_path, indices=[2])
    with pytest.raises(ValueError, match="directory"):
        VectorRerunRecorder(venv, tmp_path / "x.rrd")
    with pytest.raises(TypeError, match="vector env"):
        VectorRerunRecorder(gym.vector.SyncVectorEnv([lambda: gym.make("CartPole-v1")]), tmp_path)
    rec = VectorRerunRecorder(venv, tmp_path, indices=[1], episodes=[1], background=True)
    rec.reset(seed=0)
    while len(rec.written) < 1:
        _, _, term, trunc, _ = rec.step(np.zeros(rec.action_space.shape))
        rec.wait()
        if term[1] or trunc[1]:
            assert not rec.written  # episode 0 is not recorded
            break
    rec.step(np.zeros(rec.action_space.shape))  # NEXT_STEP (default): episode 1 starts here
    rec.close()
    assert [p.name for p in rec.written] == ["env_001_episode_0001.rrd"]
    assert "unfinished" in str(_contents(rec.written[0])[("/episode/termination", True)])


def test_recorders_refuse_minimal_info(tmp_path):
    """The recorders read the per-step info; a minimal-info env is refused up front."""
    with pytest.raises(ValueError, match="info='full'"):
        RerunRecorder(gym.make("GTMStallRecovery-v0", info="minimal"), tmp_path)
    venv = gym.make_vec(
        "GTMStallRecovery-v0", num_envs=2, vectorization_mode="vector_entry_point", info="minimal"
    )
    with pytest.raises(ValueError, match="info='full'"):
        VectorRerunRecorder(venv, tmp_path)
