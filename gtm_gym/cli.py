"""The ``gtm-gym`` command line.

Subcommands are registered in :data:`SUBCOMMANDS`: each entry is a function
that adds its parser to the argparse sub-parsers and sets ``func`` (the
handler, called with the parsed namespace, returning an exit code). A handler
reports a user error by raising :class:`CLIError` (or ``ValueError`` /
``OSError``): ``main`` prints one line ``gtm-gym: error: ...`` to stderr and
returns 2, with no traceback.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence

PROG = "gtm-gym"
RESERVED_NAMES = ("seed", "cunis2018", "cunis2019")  # the built-in models and their alias


class CLIError(Exception):
    """A user error: printed as one line on stderr, exit code 2."""


# ------------------------------------------------------------------ import-gtmpw
def _add_import_gtmpw(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "import-gtmpw",
        help="import the aerodynamic model of a GTMpw checkout under a name",
        description=(
            "Read fullenvelope_xzm.m and fullenvelope_yln.m of a GTMpw checkout (2018 "
            "private/ or 2019 +aero/+pkg/private/ layout, or a folder holding the two "
            "files) and store the polynomials as a named aero model in the data folder "
            "($GTM_GYM_DATA_DIR, else $XDG_DATA_HOME/gtm_gym). Load it with "
            "gtm_gym.aero.load(NAME)."
        ),
    )
    p.add_argument("path", metavar="PATH", help="GTMpw checkout or folder with the listings")
    p.add_argument("--name", required=True, help="name to store the model under")
    p.add_argument("--force", action="store_true", help="replace an existing model of that name")
    p.set_defaults(func=_import_gtmpw)


def _import_gtmpw(args: argparse.Namespace) -> int:
    from gtm_gym.aero.gtmpw import find_listings, parse_gtmpw
    from gtm_gym.aero.model import check_name, user_table_path

    name = check_name(args.name)
    if name.lower() in RESERVED_NAMES:
        raise CLIError(f"the name {name!r} is reserved for the built-in model; choose another")
    if name.endswith(".csv"):  # load() would read such a name as a file path
        raise CLIError(f"the name {name!r} must not end in '.csv'")
    target = user_table_path(name)
    if target.exists() and not args.force:
        raise CLIError(f"aero model {name!r} already exists ({target}); use --force to replace it")
    xzm, _ = find_listings(args.path)
    table = parse_gtmpw(args.path)
    table.save(target)  # atomic: a temporary file renamed into place
    print(
        f"stored aero model {name!r}: {table.n_terms} terms (max degree {table.max_degree}), "
        f"alpha0 = {table.alpha0_rad!r} rad ({math.degrees(table.alpha0_rad):.3f} deg)\n"
        f"  from {xzm.parent}\n"
        f"  to   {target}"
    )
    return 0


# --------------------------------------------------------------------- list-aero
def _add_list_aero(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "list-aero",
        help="list the aero model names gtm_gym.aero.load accepts",
        description="Print the names gtm_gym.aero.load accepts, one per line.",
    )
    p.set_defaults(func=_list_aero)


def _list_aero(args: argparse.Namespace) -> int:
    from gtm_gym.aero import available

    for name in available():
        print(name)
    return 0


# ------------------------------------------------------------------------ replay
def _add_replay(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay",
        help="open a .rrd recording in the rerun viewer, or record one episode of a policy",
        description=(
            "gtm-gym replay FILE.rrd opens the recording in the rerun viewer (needs a display; "
            "without one it prints how to view the file and exits 0). "
            "gtm-gym replay --policy POLICY -o OUT.rrd runs one episode and records it with "
            "gtm_gym.rerun.RerunRecorder; POLICY is 'idle' (zero actions), 'baseline', a run "
            "directory or a model.zip (trained models need the train extra and are loaded "
            "through gtm_gym.policies.load_policy)."
        ),
    )
    p.add_argument("file", nargs="?", metavar="FILE.rrd", help="recording to open")
    p.add_argument("--policy", help="idle | baseline | RUN_DIR | MODEL.zip: record an episode")
    p.add_argument("--env", default="GTMStallRecovery-v0", help="environment id")
    p.add_argument("--scenario", default=None, help="scenario name (default: the env's)")
    p.add_argument("--seed", type=int, default=0, help="reset seed (default 0)")
    p.add_argument("-o", "--output", default=None, help="output .rrd (default replay.rrd)")
    p.add_argument("--no-view", action="store_true", help="do not open the viewer afterwards")
    p.add_argument(
        "--no-normalize",
        action="store_true",
        help="run a trained model without the vecnormalize.pkl it needs beside it "
        "(raw observations; otherwise refused)",
    )
    p.set_defaults(func=_replay)


def _has_display() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _view(path: str) -> int:
    import subprocess
    from pathlib import Path

    if not Path(path).is_file():
        raise CLIError(f"no such recording: {path}")
    if not _has_display():
        print(
            f"no display found ($DISPLAY/$WAYLAND_DISPLAY unset); to view the recording run\n"
            f"  rerun {path}\n"
            "on a machine with a display (pip install rerun-sdk==0.41.* provides `rerun`)."
        )
        return 0
    subprocess.Popen([sys.executable, "-m", "rerun", str(path)])
    return 0


#: Where the training/evaluation tools (the repository's ``agents/`` folder) are found: the
#: installed package first, then ``agents`` when the repository root is on ``sys.path``.
TOOLS_PACKAGES = ("gtm_gym_agents", "agents")


def _tools_module(name: str):
    import importlib

    for pkg in TOOLS_PACKAGES:
        try:
            return importlib.import_module(f"{pkg}.{name}")
        except ModuleNotFoundError as e:
            if e.name not in (pkg, f"{pkg}.{name}"):
                raise
    raise CLIError(
        f"the {name} module of the training tools is not installed (package gtm_gym_agents, "
        "shipped with gtm-gym; or run from the repository root)"
    )


def _policy_fn(policy: str, env, normalize: bool = True):
    """``act(obs) -> action`` of one env for ``--policy``: idle, baseline or a trained model
    (with its normalisation, of the env's observation and action shapes)."""
    from pathlib import Path

    import numpy as np

    n_act = env.action_space.shape[0]
    if policy == "idle":
        return lambda obs: np.zeros(n_act)
    if policy == "baseline":
        bp = _tools_module("baseline").BaselinePolicy(
            env.unwrapped.observation_names, env.unwrapped.variant
        )

        def predict(o):
            return bp.predict(o, deterministic=True)[0]

    else:
        from gtm_gym.policies import PolicyLoadError, load_policy

        if not Path(policy).exists():
            raise CLIError(
                f"--policy {policy!r} is none of idle, baseline, a run folder or a model.zip "
                "(no such file or folder)"
            )
        try:
            predict = load_policy(  # normalises the observations itself
                policy,
                normalize=normalize,
                observation_shape=env.observation_space.shape,
                action_shape=env.action_space.shape,
            )
        except (PolicyLoadError, ImportError) as e:
            raise CLIError(f"--policy {policy!r}: {e}") from e

    def act(obs):
        return np.asarray(predict(obs[None, :]), dtype=np.float64).reshape(-1, n_act)[0]

    return act


def _replay(args: argparse.Namespace) -> int:
    if args.policy is None:
        if args.file is None:
            raise CLIError("give a FILE.rrd to open, or --policy to record an episode")
        return _view(args.file)
    if args.file is not None:
        raise CLIError("give either FILE.rrd or --policy, not both")
    from pathlib import Path

    import gymnasium as gym

    import gtm_gym  # noqa: F401  (registers the environments)
    from gtm_gym.rerun import RerunRecorder

    out = args.output or "replay.rrd"
    if not out.endswith(".rrd"):
        raise CLIError(f"the output must end in .rrd, got {out!r}")
    if args.seed < 0:
        raise CLIError(f"--seed must be an integer >= 0, got {args.seed}")
    kwargs = {}
    if args.policy not in ("idle", "baseline") and Path(args.policy).exists():
        from gtm_gym.policies import PolicyLoadError, observation_kwargs

        try:  # the observation the policy was trained on (observation_history ...)
            kwargs = observation_kwargs(args.policy)
        except PolicyLoadError as e:
            raise CLIError(f"--policy {args.policy!r}: {e}") from e
    try:
        base = gym.make(args.env, **kwargs)
    except gym.error.Error as e:
        raise CLIError(str(e)) from e
    # the policy and the scenario are checked before the recording file is created
    act = _policy_fn(args.policy, base, normalize=not args.no_normalize)
    options = {"scenario": args.scenario} if args.scenario else None
    base.reset(seed=args.seed, options=options)  # a bad scenario fails here (one line)
    env = RerunRecorder(base, out)
    obs, info = env.reset(seed=args.seed, options=options)
    steps = 0
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        steps += 1
        if terminated or truncated:
            break
    env.close()
    print(f"recorded {steps} steps ({info['termination_reason']}) to {out}")
    return 0 if args.no_view or not _has_display() else _view(out)


#: Functions that each add one subcommand; extend this to add commands.
# ------------------------------------------------------------------------ warmup
def _add_warmup(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "warmup",
        help="compile every numba kernel now (container images, cluster nodes)",
        description=(
            "Drive both environments (single and vector, serial and threaded, both "
            "integrators) once so that numba compiles every kernel into its on-disk cache; "
            "prints each compiled function and the time taken."
        ),
    )
    p.set_defaults(func=_warmup)


def _warmup(args: argparse.Namespace) -> int:
    from gtm_gym.warmup import warmup

    rows, seconds = warmup()
    for r in rows:
        src = "compiled" if r.cache_misses else "from cache"
        print(f"{r.name}: {r.signatures} signature(s), {src}")
    compiled = sum(r.cache_misses for r in rows)
    print(
        f"{len(rows)} kernels ready in {seconds:.1f} s ({compiled} signatures compiled now, "
        f"{sum(r.cache_hits for r in rows)} loaded from the cache)"
    )
    return 0


SUBCOMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [
    _add_import_gtmpw,
    _add_list_aero,
    _add_replay,
    _add_warmup,
]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog=PROG, description="Stall and upset recovery environments for NASA's GTM."
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def _one_line(message: str) -> str:
    return " ".join(str(message).split()) or "unknown error"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 2 error)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help (0) or a usage error (2, already printed by argparse)
        return e.code if isinstance(e.code, int) else 2
    try:
        return int(args.func(args))
    except (CLIError, ValueError, OSError) as e:
        print(f"{PROG}: error: {_one_line(str(e))}", file=sys.stderr)
        return 2


def replay_main(argv: Sequence[str] | None = None) -> int:
    """``gtm-replay ...``: the same as ``gtm-gym replay ...``."""
    return main(["replay", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
