"""benchmarks/oracle_import.py and oracle_report.py, and the coverage figures the oracle page
quotes (agents.oracle.coverage_summary)."""

from __future__ import annotations

from pathlib import Path

import pytest
from script_util import load_script

ROOT = Path(__file__).resolve().parents[1]


def test_summary_counts_outcomes_per_scenario_and_wall_time():
    from agents.oracle import coverage_summary

    rows = [
        {"scenario": "stall", "outcome": "found", "wall_time_s": 10.0},
        {"scenario": "nose_low", "outcome": "found", "wall_time_s": 2.0},
        {"scenario": "nose_low", "outcome": "infeasible_by_probe", "wall_time_s": 30.0},
    ]
    assert coverage_summary(rows).splitlines() == [
        "nose_low: 1 found, 1 infeasible_by_probe",
        "stall: 1 found",
        "wall time: 42 s over 3 starts, median 10.0 s, mean 14.0 s per start",
    ]


def test_report_replays_on_the_suites_fit():
    """oracle_report.py replays each stored row with the env arguments of the suite its
    command names (the rows do not repeat them): the corrected fit's rows on cunis2019."""
    from agents.oracle import suite_env_kwargs

    cmd = "gtm-oracle --suite configs/benchmarks/longitudinal_cunis2019.yaml --out x --jit"
    assert suite_env_kwargs(cmd, ROOT) == {"aero": "cunis2019"}
    assert suite_env_kwargs(cmd.replace("_cunis2019", ""), ROOT) == {}
    assert suite_env_kwargs("gtm-oracle --out x", ROOT) == {}


def _load():
    mod = load_script("benchmarks/oracle_import.py")
    return mod


def _run(folder: Path, command: str, rows: list[tuple[str, int, float]]) -> None:
    import json

    folder.mkdir(parents=True, exist_ok=True)
    results = [
        {"scenario": sc, "seed": seed, "outcome": "found", "wall_time_s": wall, "actions": [[wall]]}
        for sc, seed, wall in rows
    ]
    (folder / "oracle.json").write_text(json.dumps({"command": command, "results": results}))


def test_replace_scenarios_keeps_the_other_rows_and_the_command(tmp_path, capsys):
    """--replace-scenarios swaps one scenario's rows (and actions) for a run's and keeps
    the results folder's other rows and its command (a new scenario joins the command's
    --scenarios); a run with other options is refused."""
    import json

    mod = _load()
    opts = "--suite s.yaml --workers 1 --max-iter 300"
    dst_cmd = f"gtm-oracle {opts} --out {tmp_path / 'dst'} --scenarios stall,deep_stall"
    _run(
        tmp_path / "dst",
        dst_cmd,
        [("stall", 0, 1.0), ("deep_stall", 0, 2.0), ("deep_stall", 1, 3.0)],
    )
    src_cmd = f"gtm-oracle {opts} --scenarios deep_stall --out {tmp_path / 'src'}"
    _run(tmp_path / "src", src_cmd, [("deep_stall", 0, 20.0), ("deep_stall", 1, 30.0)])
    assert mod.main([str(tmp_path / "src"), str(tmp_path / "dst"), "--replace-scenarios"]) == 0
    data = json.loads((tmp_path / "dst" / "oracle.json").read_text())
    assert data["command"] == dst_cmd
    got = {(r["scenario"], r["seed"]): (r["wall_time_s"], r["actions"]) for r in data["results"]}
    assert got == {
        ("stall", 0): (1.0, [[1.0]]),
        ("deep_stall", 0): (20.0, [[20.0]]),
        ("deep_stall", 1): (30.0, [[30.0]]),
    }
    csv_text = (tmp_path / "dst" / "oracle.csv").read_text()
    assert csv_text.splitlines()[0] == f"# regenerate: {dst_cmd}"
    # other options (another iteration cap): refused, the folder unchanged
    _run(tmp_path / "other", src_cmd.replace("300", "600"), [("deep_stall", 0, 5.0)])
    assert mod.main([str(tmp_path / "other"), str(tmp_path / "dst"), "--replace-scenarios"]) == 2
    assert "differ beyond --out, --workers and --scenarios" in capsys.readouterr().err
    assert json.loads((tmp_path / "dst" / "oracle.json").read_text()) == data
    # another --workers solves each start alike: accepted, the folder's command kept
    w2 = src_cmd.replace("--workers 1", "--workers 2")
    _run(tmp_path / "w2", w2, [("deep_stall", 0, 6.0), ("deep_stall", 1, 7.0)])
    assert mod.main([str(tmp_path / "w2"), str(tmp_path / "dst"), "--replace-scenarios"]) == 0
    data = json.loads((tmp_path / "dst" / "oracle.json").read_text())
    assert data["command"] == dst_cmd
    assert sorted((r["scenario"], r["seed"], r["wall_time_s"]) for r in data["results"]) == [
        ("deep_stall", 0, 6.0),
        ("deep_stall", 1, 7.0),
        ("stall", 0, 1.0),
    ]
    # a scenario the folder's command does not run yet: added, and to the command
    _run(tmp_path / "nl", src_cmd.replace("deep_stall", "nose_low"), [("nose_low", 0, 5.0)])
    assert mod.main([str(tmp_path / "nl"), str(tmp_path / "dst"), "--replace-scenarios"]) == 0
    data = json.loads((tmp_path / "dst" / "oracle.json").read_text())
    assert data["command"] == dst_cmd.replace("stall,deep_stall", "stall,deep_stall,nose_low")
    assert len(data["results"]) == 4


def test_import_keeps_the_rows_of_the_same_command_on_other_workers(tmp_path, capsys):
    """The default mode adds a run's rows to a folder made by the same command but --out and
    --workers (how many starts are solved at once), under the run's command with --out set to
    the folder; a folder of another selection needs --replace, which drops its rows."""
    import json

    mod = _load()
    opts = "--suite s.yaml --max-iter 300 --scenarios stall"
    _run(tmp_path / "dst", f"gtm-oracle {opts} --out old --workers 2", [("stall", 0, 1.0)])
    src_cmd = f"gtm-oracle {opts} --workers 1 --out {tmp_path / 'src'}"
    _run(tmp_path / "src", src_cmd, [("stall", 1, 2.0)])
    assert mod.main([str(tmp_path / "src"), str(tmp_path / "dst")]) == 0
    data = json.loads((tmp_path / "dst" / "oracle.json").read_text())
    assert data["command"] == src_cmd.replace(str(tmp_path / "src"), str(tmp_path / "dst"))
    assert sorted(r["seed"] for r in data["results"]) == [0, 1]
    other = f"gtm-oracle {opts} --workers 1 --seeds 3 --out {tmp_path / 'o'}"
    _run(tmp_path / "o", other, [("stall", 3, 3.0)])
    assert mod.main([str(tmp_path / "o"), str(tmp_path / "dst")]) == 2
    assert "holds rows of another command" in capsys.readouterr().err
    assert mod.main([str(tmp_path / "o"), str(tmp_path / "dst"), "--replace"]) == 0
    data = json.loads((tmp_path / "dst" / "oracle.json").read_text())
    assert [r["seed"] for r in data["results"]] == [3]


def test_merge_adds_the_rows_of_a_split_run_under_the_folders_command(tmp_path, capsys):
    """--merge adds a run's rows to the folder's (a start in both: the run's row) when the two
    commands differ only in which starts they select and on how many processes; a row the
    folder's command would not solve (a seed past its --max-starts) and a run with another
    solver option are refused, the folder unchanged; a new scenario joins its --scenarios."""
    import json

    mod = _load()
    suite = ROOT / "configs" / "benchmarks" / "full.yaml"  # seeds 0-49 of each scenario
    opts = f"--suite {suite} --max-iter 300 --max-wall 1200"
    dst_cmd = (
        f"gtm-oracle {opts} --out {tmp_path / 'dst'} --workers 2 --max-starts 10 "
        "--scenarios stall,deep_stall"
    )
    _run(tmp_path / "dst", dst_cmd, [("stall", 0, 1.0), ("deep_stall", 0, 2.0)])
    part = f"gtm-oracle {opts} --out {tmp_path / 'b'} --workers 1 --max-starts 10"
    _run(
        tmp_path / "b",
        f"{part} --seeds 5,9,0 --scenarios mixed,stall",
        [("mixed", 5, 50.0), ("mixed", 9, 90.0), ("stall", 0, 10.0)],
    )
    assert mod.main([str(tmp_path / "b"), str(tmp_path / "dst"), "--merge"]) == 0
    data = json.loads((tmp_path / "dst" / "oracle.json").read_text())
    assert data["command"] == dst_cmd.replace("stall,deep_stall", "stall,deep_stall,mixed")
    got = {(r["scenario"], r["seed"]): (r["wall_time_s"], r["actions"]) for r in data["results"]}
    assert got == {
        ("stall", 0): (10.0, [[10.0]]),
        ("deep_stall", 0): (2.0, [[2.0]]),
        ("mixed", 5): (50.0, [[50.0]]),
        ("mixed", 9): (90.0, [[90.0]]),
    }
    csv_text = (tmp_path / "dst" / "oracle.csv").read_text()
    assert csv_text.splitlines()[0] == f"# regenerate: {data['command']}"
    # seed 10 is past the folder's --max-starts 10 (seeds 0-9): its command would not solve it
    _run(tmp_path / "far", f"{part} --seeds 10 --scenarios stall", [("stall", 10, 1.0)])
    assert mod.main([str(tmp_path / "far"), str(tmp_path / "dst"), "--merge"]) == 2
    assert "stall seed 10 is not a start" in capsys.readouterr().err
    # another iteration cap changes how a start is solved: refused
    _run(tmp_path / "it", part.replace("300", "600"), [("stall", 1, 1.0)])
    assert mod.main([str(tmp_path / "it"), str(tmp_path / "dst"), "--merge"]) == 2
    assert "the commands differ beyond --out, --scenarios" in capsys.readouterr().err
    assert json.loads((tmp_path / "dst" / "oracle.json").read_text()) == data
    assert mod.main([str(tmp_path / "it"), str(tmp_path / "dst"), "--merge", "--replace"]) == 2
    assert "exclude each other" in capsys.readouterr().err


def test_summary_gives_the_replayed_loss_of_the_found_starts_only():
    from agents.oracle import coverage_summary

    rows = [
        {
            "scenario": "stall",
            "outcome": "found",
            "found": True,
            "wall_time_s": 1.0,
            "replay_altitude_loss_m": 2.0,
        },
        {
            "scenario": "stall",
            "outcome": "found",
            "found": "True",
            "wall_time_s": 1.0,
            "replay_altitude_loss_m": 4.0,
        },
        {
            "scenario": "stall",
            "outcome": "none_found",
            "found": False,
            "wall_time_s": 1.0,
            "replay_altitude_loss_m": 99.0,
        },
    ]
    assert coverage_summary(rows).splitlines()[0] == (
        "stall: 2 found, 1 none_found; replayed loss of the found mean 3.00 m (2.00-4.00)"
    )


def test_summary_prints_the_oracle_columns_of_a_policys_results(tmp_path, capsys):
    """--policy-results: the results table's oracle columns from gtm-eval's results.json on
    the committed 2018 longitudinal oracle data (a policy losing twice the oracle's altitude
    on every nose_low start the oracle recovers, and failing the others)."""
    import json

    from agents.oracle import read_results
    from tests.script_util import ROOT, load_script

    folder = ROOT / "benchmarks/results/oracle_longitudinal"
    rows = [r for r in read_results(folder / "oracle.csv") if r["scenario"] == "nose_low"]
    recovered = [r for r in rows if r["replay_termination_reason"] == "success"]
    episodes = {
        "nose_low": [
            {
                "seed": int(r["seed"]),
                "recovered": r in recovered,
                "altitude_loss_m": 2.0 * max(1.0, float(r["replay_altitude_loss_m"])),
            }
            for r in rows
        ]
    }
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"episodes": episodes}))
    mod = load_script("benchmarks/oracle_summary.py")
    assert mod.main([str(folder), "--policy-results", str(path)]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.startswith("| nose_low |"))
    cells = [c.strip() for c in line.strip().strip("|").split("|")]
    # success on the oracle's recoveries (all) with its Wilson interval; the ratio is 2 on
    # every start, so its bootstrap interval is the point; the mean losses over those starts
    assert cells[3].startswith("100% [") and cells[3].endswith(", 100%]"), line
    assert cells[4] == "2.00 [2.00, 2.00]", line
    ora = [float(r["replay_altitude_loss_m"]) for r in recovered]
    pol = [2.0 * max(1.0, o) for o in ora]
    assert cells[5] == f"{sum(pol) / len(pol):.1f} / {sum(ora) / len(ora):.1f}", line
    assert f"({len(recovered)})" in line
    assert mod.main([str(folder), "--policy-results", str(tmp_path / "none.json")]) == 2


def test_summary_counts_the_source_of_the_recoveries_and_ipopt_convergence():
    """A recovery that is a controller's flight is an upper bound, not IPOPT's optimum: the
    summary says how many found starts each source gave and how many solves converged."""
    from agents.oracle import coverage_summary

    def row(source, status, found=True):
        return {
            "scenario": "nose_low",
            "outcome": "found" if found else "none_found",
            "found": found,
            "source": source if found else "",
            "status": status,
            "wall_time_s": 1.0,
            "replay_altitude_loss_m": 10.0,
        }

    rows = [
        row("ipopt", "Solve_Succeeded"),
        row("policy_guess", "Maximum_Iterations_Exceeded"),
        row("ipopt", "Solved_To_Acceptable_Level"),
        row("", "Restoration_Failed", found=False),
    ]
    assert coverage_summary(rows).splitlines()[0] == (
        "nose_low: 3 found, 1 none_found; replayed loss of the found mean 10.00 m "
        "(10.00-10.00); found by ipopt 2, policy_guess 1; IPOPT converged 2 of 4"
    )


def test_report_table_flies_the_stored_plan():
    """oracle_report.py's flight table of a stored oracle plan, as agents.oracle.replay flies
    it (its stored replay loss, bit for bit; the actions it applied are the plan's, the last
    one held): one row per 5 agent steps with the variant's action names, the plan's actions
    in the action columns and no bank on the longitudinal model."""
    import json

    import numpy as np

    from agents.oracle import replay

    mod = load_script("benchmarks/oracle_report.py")
    data = json.loads(
        (ROOT / "benchmarks/results/oracle_longitudinal_cunis2019/oracle.json").read_text()
    )
    r = next(r for r in data["results"] if r["found"])
    acts = np.array(r["actions"])
    rp = replay(r["env_id"], r["scenario"], int(r["seed"]), acts, {"aero": "cunis2019"})
    assert rp["metrics"]["altitude_loss_m"] == r["replay_altitude_loss_m"]
    n = min(len(acts), len(rp["actions"]))
    assert np.array_equal(rp["actions"][:n], acts[:n])
    table = mod.flight_table({"oracle": rp}, mod.ACTION_NAMES[acts.shape[1]]).splitlines()
    assert table[0].endswith("| elevator | throttle |")
    assert len(table) == 2 + -(-len(rp["actions"]) // 5)
    first = table[2].split(" | ")
    assert first[5] == "0.0"  # bank
    assert first[6:8] == [f"{acts[0, 0]:+.2f}", f"{acts[0, 1]:+.2f} |"]


def test_stored_longitudinal_demonstrations_replay_to_their_recoveries():
    """The oracle flights agents.clone learns from (benchmarks/results/*_demos, longitudinal)
    are the env's own: each stored recovery, replayed through gym.make with its suite's env
    arguments (the 2.4 g limit, the fit) from its seed, ends in success with its stored
    altitude loss bit for bit, and every start the CSV calls found is in the JSON."""
    import json

    import numpy as np

    from agents.oracle import read_results, replay, suite_env_kwargs

    folders = sorted((ROOT / "benchmarks/results").glob("oracle_longitudinal*_demos"))
    assert len(folders) >= 3, folders
    for folder in folders:
        data = json.loads((folder / "oracle.json").read_text())
        kw = suite_env_kwargs(data["command"], root=ROOT)
        assert kw["failure"]["nz_max"] == 2.4, folder
        found = [r for r in data["results"] if r["found"]]
        csv_found = {
            (r["scenario"], int(r["seed"]))
            for r in read_results(folder / "oracle.csv")
            if r["found"]
        }
        assert {(r["scenario"], int(r["seed"])) for r in found} == csv_found, folder
        for r in found:
            rp = replay(r["env_id"], r["scenario"], int(r["seed"]), np.array(r["actions"]), kw)
            where = f"{folder.name} {r['scenario']} seed {r['seed']}"
            assert rp["metrics"]["termination_reason"] == "success", where
            assert rp["metrics"]["altitude_loss_m"] == r["replay_altitude_loss_m"], where


def test_summary_compares_several_policies_on_the_starts_all_recover(tmp_path, capsys):
    """--policy-results A B: each file's columns over the starts every file recovers, so a
    policy that also recovers a start the other misses is not charged for it in the ratio."""
    import json

    from agents.oracle import read_results
    from tests.script_util import ROOT, load_script

    folder = ROOT / "benchmarks/results/oracle_longitudinal"
    rows = [r for r in read_results(folder / "oracle.csv") if r["scenario"] == "nose_low"]
    recovered = [r for r in rows if r["replay_termination_reason"] == "success"]
    paths = []
    for name, factor, miss in (("a", 2.0, None), ("b", 3.0, int(recovered[0]["seed"]))):
        eps = [
            {
                "seed": int(r["seed"]),
                "recovered": r in recovered and int(r["seed"]) != miss,
                "altitude_loss_m": factor * max(1.0, float(r["replay_altitude_loss_m"])),
            }
            for r in rows
        ]
        paths.append(tmp_path / f"{name}.json")
        paths[-1].write_text(json.dumps({"episodes": {"nose_low": eps}}))
    mod = load_script("benchmarks/oracle_summary.py")
    assert mod.main([str(folder), "--policy-results", *map(str, paths)]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("| nose_low |")]
    cells = [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in lines]
    assert [c[1] for c in cells] == [str(len(recovered) - 1)] * 2  # the start b misses is out
    assert [c[4] for c in cells] == ["2.00 [2.00, 2.00]", "3.00 [3.00, 3.00]"]


def test_import_names_an_unreadable_folder(tmp_path, capsys):
    """A source or results folder without a readable oracle.json is a one-line error naming
    the file (exit 2), not a traceback, in every mode."""
    mod = _load()
    assert mod.main([str(tmp_path / "none"), str(tmp_path / "dst")]) == 2
    assert f"{tmp_path / 'none' / 'oracle.json'}: No such file" in capsys.readouterr().err
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "oracle.json").write_text("{")
    assert mod.main([str(tmp_path / "bad"), str(tmp_path / "dst")]) == 2
    assert "oracle.json: not JSON" in capsys.readouterr().err
    _run(
        tmp_path / "src", "gtm-oracle --suite s.yaml --out x --scenarios stall", [("stall", 0, 1.0)]
    )
    for mode in ("--merge", "--replace-scenarios"):
        assert mod.main([str(tmp_path / "src"), str(tmp_path / "bad"), mode]) == 2
        assert "oracle.json: not JSON" in capsys.readouterr().err


def test_report_names_an_unreadable_folder_or_policy(tmp_path, capsys):
    """oracle_report.py: a folder without a readable oracle.json, or a --policy that does not
    load, is a one-line error (exit 2) naming it, before anything is flown."""
    mod = load_script("benchmarks/oracle_report.py")
    assert mod.main([str(tmp_path / "none"), "--plots", "0"]) == 2
    assert f"cannot read {tmp_path / 'none' / 'oracle.json'}" in capsys.readouterr().err
    folder = ROOT / "benchmarks" / "results" / "oracle_full_warm"
    assert mod.main([str(folder), "--policy", str(tmp_path / "none"), "--plots", "0"]) == 2
    assert f"--policy {tmp_path / 'none'}: model file not found" in capsys.readouterr().err


def test_a_resume_keeps_a_header_that_regenerates_every_row(tmp_path, capsys):
    """gtm-oracle resumed into a folder stores, as its first line, a command that regenerates
    every row: the folder's own when the run solves part of its selection, the folder's with
    the run's new scenarios added, the run's when it holds the folder's selection; a run with
    other solver options, or whose selection and the folder's hold neither the other, is
    refused before it solves anything (one header could not regenerate every row)."""
    import json

    from agents import oracle
    from agents.evaluate import load_suite

    suite = load_suite(ROOT / "configs" / "benchmarks" / "full.yaml")  # seeds 0-49 each
    base = "gtm-oracle --suite configs/benchmarks/full.yaml --out o --max-iter 300"
    stored = f"{base} --workers 2 --max-starts 10 --scenarios stall,high_bank"
    part = f"{base} --workers 1 --max-starts 10 --scenarios stall"
    assert oracle.resume_command(stored, part, suite) == stored
    assert oracle.resume_command(stored, f"{part} --seeds 3,4", suite) == stored
    mixed = part.replace("--scenarios stall", "--scenarios mixed,stall")
    assert oracle.resume_command(stored, mixed, suite) == stored.replace(
        "stall,high_bank", "stall,high_bank,mixed"
    )
    wider = f"{base} --workers 1 --max-starts 20 --scenarios high_bank,stall"
    assert oracle.resume_command(stored, wider, suite) == wider
    # more seeds of one scenario only: neither command regenerates the other's rows
    with pytest.raises(ValueError, match="no one command selects both"):
        oracle.resume_command(stored, part.replace("--max-starts 10", "--max-starts 20"), suite)
    assert oracle.selected_starts(suite, oracle.split_command(f"{part} --seeds 3,12")[1]) == [
        ("stall", 3)
    ]
    with pytest.raises(ValueError, match="holds rows of another command"):
        oracle.resume_command(stored, part.replace("300", "600"), suite)
    # every stored results folder resumes with its own command
    for path in sorted((ROOT / "benchmarks" / "results").glob("oracle*/oracle.json")):
        cmd = json.loads(path.read_text())["command"]
        own = load_suite(ROOT / oracle.split_command(cmd)[0][1])
        assert oracle.resume_command(cmd, cmd, own) == cmd, path
    # the CLI refuses other solver options, before any solve
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "oracle.json").write_text(
        json.dumps({"command": stored.replace("--out o", f"--out {tmp_path / 'o'}"), "results": []})
    )
    args = ["--suite", str(ROOT / "configs/benchmarks/full.yaml"), "--out", str(tmp_path / "o")]
    assert oracle.main([*args, "--max-iter", "600", "--scenarios", "stall"]) == 2
    err = capsys.readouterr().err
    assert "cannot resume into" in err and "holds rows of another command" in err
