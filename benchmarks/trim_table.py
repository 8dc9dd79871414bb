"""Level-flight trims of the seed GTM at 30..50 m/s, as a Markdown table.

``FullModel()`` (the report's 6-DoF aero, ``Parameters.seed()``), wings level,
gamma = 0, solved by :func:`gtm_gym.dynamics.trim_level`. The residual is the
max abs of the state derivatives that must vanish (m/s^2, rad/s^2).
Run: ``.venv/bin/python benchmarks/trim_table.py``.
"""

from __future__ import annotations

from gtm_gym.dynamics import FullModel, trim_level

SPEEDS = (30.0, 35.0, 40.0, 45.0, 50.0)


def table(speeds=SPEEDS) -> str:
    """The Markdown table of the level trims at ``speeds`` (m/s)."""
    model = FullModel()
    rows = [
        "| V (m/s) | alpha (deg) | eta (deg) | thrust (N) | residual |",
        "|---:|---:|---:|---:|---:|",
    ]
    for V in speeds:
        t = trim_level(model, V)
        rows.append(
            f"| {V:.0f} | {t.alpha_deg:.3f} | {t.eta_deg:.3f} | {t.thrust_n:.2f} "
            f"| {t.residual:.1e} |"
        )
    return "\n".join(rows)


if __name__ == "__main__":
    import argparse

    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # --help
    print(table())
