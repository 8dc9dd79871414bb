"""Which model: the 2018 fit (cunis2018) and the corrected 2019 fit (cunis2019) side by side.

Each built-in model with the parameter set it is meant for (cunis2018: the report's values,
cunis2019: the NASA design values), actuator lags on. Prints Markdown tables of: level trims at
30-50 m/s; the high-alpha equilibrium at full nose-up elevator and idle; the flight modes at the
35 m/s trim (longitudinal from the longitudinal model, lateral from the 6-DoF model less those);
a +-5 deg elevator doublet and a +-5 deg aileron doublet from that trim (1 s each way, then
back to trim, 6 s in all). Run::

    python benchmarks/compare_models.py
"""

from __future__ import annotations

import math

import numpy as np

from gtm_gym.dynamics import (
    FullModel,
    LongitudinalModel,
    eigenvalues,
    equilibria,
    stall_speed,
    trim_level,
)

FITS = ("cunis2018", "cunis2019")
SPEEDS = (30.0, 35.0, 40.0, 45.0, 50.0)


def fmt_eig(z: complex) -> str:
    if abs(z.imag) < 1e-9:
        return f"{z.real:.3g}"
    return f"{z.real:.3g} ± {abs(z.imag):.3g}j"


def modes(name: str) -> dict[str, str]:
    """Flight modes at the 35 m/s trim (rigid-body, no actuator states)."""
    full = FullModel(aero=name, surface_lag=False, engine_lag=False)
    lon = LongitudinalModel(aero=name, surface_lag=False, engine_lag=False)
    e_full = list(eigenvalues(full, *_trim(full), reduced=True))
    e_lon = list(eigenvalues(lon, *_trim(lon), reduced=True))
    lateral = list(e_full)
    for z in e_lon:  # the longitudinal modes appear in the 6-DoF set too: remove them
        lateral.pop(int(np.argmin([abs(w - z) for w in lateral])))
    out = {}
    pairs = sorted({complex(z.real, abs(z.imag)) for z in e_lon if abs(z.imag) > 1e-9}, key=abs)
    reals = sorted((z.real for z in e_lon if abs(z.imag) <= 1e-9), key=abs)
    if len(pairs) == 2:
        out["phugoid"], out["short period"] = fmt_eig(pairs[0]), fmt_eig(pairs[1])
    else:  # no short-period oscillation: the fast pitch modes are real poles
        out["phugoid"] = fmt_eig(pairs[0]) if pairs else "-"
        out["short period"] = "real: " + ", ".join(f"{r:.3g}" for r in reals)
    lat_pairs = [complex(z.real, abs(z.imag)) for z in lateral if z.imag > 1e-9]
    lat_reals = sorted((z.real for z in lateral if abs(z.imag) <= 1e-9), key=abs)
    out["spiral"] = f"{lat_reals[0]:.3g}"
    out["roll"] = f"{lat_reals[-1]:.3g}"
    if lat_pairs:
        out["Dutch roll"] = fmt_eig(lat_pairs[0])
    else:
        out["Dutch roll"] = "real: " + ", ".join(f"{r:.3g}" for r in lat_reals[1:-1])
    return out


def _trim(model):
    r = trim_level(model, 35.0)
    return r.state, r.controls


def doublet(name: str, channel: str) -> dict[str, float]:
    """+-5 deg doublet on ``channel`` ('eta' or 'xi') from the 35 m/s trim, 6 s."""
    m = FullModel(aero=name)
    r = trim_level(m, 35.0)
    x = r.state.copy()
    u0 = r.controls.copy()
    k = 1 if channel == "eta" else 0
    dt, n = m.dt, int(round(6.0 / m.dt))
    rows = []
    for i in range(n):
        t = i * dt
        u = u0.copy()
        if t < 1.0:
            u[k] += math.radians(-5.0)  # elevator: nose up first; aileron: right roll first
        elif t < 2.0:
            u[k] += math.radians(5.0)
        x = m.step(x, u)
        o = m.outputs(x, u)
        rows.append((o["q"], o["alpha"], o["phi"]))
    a = np.array(rows, dtype=float)
    return {
        "q_min_dps": math.degrees(a[:, 0].min()),
        "q_max_dps": math.degrees(a[:, 0].max()),
        "alpha_min_deg": math.degrees(a[:, 1].min()),
        "alpha_max_deg": math.degrees(a[:, 1].max()),
        "bank_max_deg": math.degrees(np.abs(a[:, 2]).max()),
    }


def main() -> None:
    print("## Level trims (alpha deg / eta deg / thrust N)\n")
    print("| V (m/s) | " + " | ".join(FITS) + " |")
    print("|---:|" + "---:|" * len(FITS))
    models = {n: FullModel(aero=n) for n in FITS}
    for V in SPEEDS:
        cells = []
        for n in FITS:
            r = trim_level(models[n], V)
            cells.append(f"{r.alpha_deg:.3f} / {r.eta_deg:.3f} / {r.thrust_n:.2f}")
        print(f"| {V:g} | " + " | ".join(cells) + " |")
    print("\n## Stall speed and the high-alpha equilibrium (eta -30 deg, idle)\n")
    print(
        "| model | 1-g stall speed (m/s) | alpha (deg) | V (m/s) | gamma (deg) "
        "| unstable roots, 6-DoF (1/s) |"
    )
    print("|---|---:|---:|---:|---:|---|")
    for n in FITS:
        m = FullModel(aero=n, surface_lag=False, engine_lag=False)
        eq = equilibria(m, math.radians(-30.0), m.params.thrust_idle_n)[-1]
        eig = eigenvalues(m, eq.state, eq.controls, reduced=True)
        bad = ", ".join(fmt_eig(z) for z in eig if z.real > 0 and z.imag >= 0) or "none"
        print(
            f"| {n} | {stall_speed(m)[0]:.2f} | {eq.alpha_deg:.2f} | {eq.V:.2f} | "
            f"{eq.gamma_deg:.2f} | {bad} |"
        )
    print("\n## Flight modes at the 35 m/s trim (eigenvalues, 1/s)\n")
    names = ("short period", "phugoid", "roll", "Dutch roll", "spiral")
    print("| mode | " + " | ".join(FITS) + " |")
    print("|---|" + "---|" * len(FITS))
    ms = {n: modes(n) for n in FITS}
    for mode in names:
        print(f"| {mode} | " + " | ".join(ms[n][mode] for n in FITS) + " |")
    print("\n## Doublets from the 35 m/s trim (+-5 deg, 1 s each way, actuator lags on)\n")
    print("| response | " + " | ".join(FITS) + " |")
    print("|---|" + "---:|" * len(FITS))
    el = {n: doublet(n, "eta") for n in FITS}
    ai = {n: doublet(n, "xi") for n in FITS}
    print(
        "| elevator doublet: pitch rate (deg/s) | "
        + " | ".join(f"{el[n]['q_min_dps']:.1f} .. {el[n]['q_max_dps']:.1f}" for n in FITS)
        + " |"
    )
    print(
        "| elevator doublet: alpha (deg) | "
        + " | ".join(f"{el[n]['alpha_min_deg']:.2f} .. {el[n]['alpha_max_deg']:.2f}" for n in FITS)
        + " |"
    )
    print(
        "| aileron doublet: largest bank (deg) | "
        + " | ".join(f"{ai[n]['bank_max_deg']:.2f}" for n in FITS)
        + " |"
    )


if __name__ == "__main__":
    import argparse

    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # --help
    main()
