"""drivedyn against ROSS on damped, anisotropic, cross-coupled bearings: damped modes, unbalance, bearing loads.

    python benchmarks/ross_rotordynamics.py

Two systems, each on four (or two) eight-coefficient bearings that are anisotropic, damped,
cross-coupled (kxy ≠ kyx, cxy ≠ cyx) and speed-dependent (a two-point table, linear in both codes):

* ``single``: a steel shaft (1 m, 50 mm) with a 20 kg point disk at 0.4 m; ``single_rayleigh`` the
  same with stationary Rayleigh shaft damping α·M + β·K (ROSS's shaft-element ``alpha``, ``beta``);
* ``geared``: the two-shaft spur drive of Chapter 2 (Table 2.3 masses, inertias, base radii;
  steel shafts, d = 45 mm, km = 2e8 N/m), ROSS as two Rotors joined by a MultiRotor gear mesh
  (pressure angle 0, line of action along ROSS y = drivedyn z, 40 : 50 teeth = R1 : R2).

Compared at several speeds: every damped eigenvalue λ = σ + iω_d below 400 Hz (damped frequency
and log decrement δ = −2πσ/ω_d), and over speed the unbalance response (complex y, z amplitudes
at the disks: amplitude and phase) and the dynamic bearing forces (K + iΩC)·w.  Euler–Bernoulli
in both (ROSS shaft elements without shear, rotary inertia and shaft gyroscopics; disks carry
their Ip gyroscopics in both).  ROSS's finite elements converge like h⁴: it is run with N and 2N
elements and Richardson-extrapolated (f_2N + (f_2N − f_N)/15), which removes its discretisation
error to well below the differences reported.  Mapping: ROSS x, y = drivedyn y (u), z (v); both
spin from x towards y and give the bearing force as −K·w − C·ẇ.

ROSS needs Python >= 3.13: its own venv at ~/.cache/drivedyn/ross-venv (see ross_single_shaft.py);
ROSS is never a drivedyn dependency.  tests/test_ross.py runs the same comparison (skipped without
that venv).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

from drivedyn import BasisSizes, Bearing, Disk, Drive, DriveSystem, GearMesh, Shaft
from drivedyn.model import BearingCoefficients
from drivedyn.unbalance import Unbalance, unbalance_response

VENV = Path(os.environ.get("DRIVEDYN_ROSS_VENV", Path.home() / ".cache" / "drivedyn" / "ross-venv"))
E, G, RHO = 211e9, 81.2e9, 7810.0
TABLE_RPM = (0.0, 12000.0)  # bearing coefficient table (linear between, both codes)
# (kxx, kxy, kyx, kyy, cxx, cxy, cyx, cyy) at the two table speeds
BRG = {
    "A": ((2.0e7, 3.0e6, -5.0e6, 1.0e7, 3.0e3, 2.0e2, -1.0e2, 2.0e3), (2.6e7, 4.0e6, -7.0e6, 1.4e7, 2.5e3, 3.0e2, -2.0e2, 1.6e3)),
    "B": ((1.5e7, 1.0e6, -2.0e6, 0.8e7, 2.0e3, 1.0e2, 0.0, 1.5e3), (1.9e7, 2.0e6, -4.0e6, 1.1e7, 1.8e3, 1.5e2, -5.0e1, 1.2e3)),
}
MODAL_RPM = (0.0, 3000.0, 6000.0, 9000.0)
UNB_RPM = tuple(np.linspace(500.0, 9000.0, 18).tolist())
FMAX_HZ = 400.0
U_AMOUNT = 1e-4  # kg·m (100 g·mm)
RAYLEIGH = (2.0, 2e-5)  # stationary shaft damping α (1/s), β (s) of case "single_rayleigh" (ROSS ShaftElement alpha, beta)

SINGLE = {"L": 1.0, "d": 0.05, "disk": (20.0, 0.12, 0.24), "x": 0.4, "N": 20}
# case "single_timoshenko": a stubby shaft (L/d = 5) where shear and rotary inertia matter, Timoshenko in
# both codes (ROSS: shear_effects, rotary_inertia and the shaft's own gyroscopics; Cowper's κ in both)
SINGLE_T = {"L": 0.6, "d": 0.12, "disk": (20.0, 0.12, 0.24), "x": 0.25, "N": 12}
SPUR = {"d": 0.045, "L1": 0.8, "L2": 1.0, "a": 0.4, "b": 0.5, "km": 2e8, "le": 0.05}
GEAR1, GEAR2 = (3.0, 0.01687, 0.03375, 0.15), (3.75, 0.03296, 0.06592, 0.1875)  # m, Id, Ip, base radius (Table 2.3)
TEETH = (40, 50)


def coefficients(tag: str) -> BearingCoefficients:
    a, b = BRG[tag]
    return BearingCoefficients(TABLE_RPM, *((x, y) for x, y in zip(a, b, strict=True)))


def single_system(rayleigh: tuple[float, float] = (0.0, 0.0), timoshenko: bool = False) -> DriveSystem:
    s = SINGLE_T if timoshenko else SINGLE
    shaft = Shaft.circular("shaft", s["L"], s["d"], E, G, RHO, left_bearing=Bearing.by_coefficients(coefficients("A")),
                           right_bearing=Bearing.by_coefficients(coefficients("B")), theory="timoshenko" if timoshenko else "euler-bernoulli",
                           ).with_(rayleigh_alpha=rayleigh[0], rayleigh_beta=rayleigh[1])  # fmt: skip
    m, i_d, i_p = s["disk"]
    return DriveSystem("single", (shaft,), (Disk("disk", "shaft", s["x"], 0.0, 0.0, m, i_p, i_d, i_d, s["d"]),), ())


def geared_system() -> DriveSystem:
    s = SPUR
    shafts = (
        Shaft.circular("shaft1", s["L1"], s["d"], E, G, RHO, left_bearing=Bearing.by_coefficients(coefficients("A")),
                       right_bearing=Bearing.by_coefficients(coefficients("B"))),
        Shaft.circular("shaft2", s["L2"], s["d"], E, G, RHO, left_bearing=Bearing.by_coefficients(coefficients("B")),
                       right_bearing=Bearing.by_coefficients(coefficients("A"))),
    )  # fmt: skip
    disks = tuple(
        Disk(f"gear{i}", f"shaft{i}", x, 0.0, 0.0, g[0], g[2], g[1], g[1], g[3])
        for i, x, g in ((1, s["a"], GEAR1), (2, s["b"], GEAR2))
    )
    return DriveSystem("geared", shafts, disks, (GearMesh("mesh", "gear1", "gear2", s["km"]),))


def drivedyn_results(system: DriveSystem, basis: BasisSizes, unbalance_disk: str) -> dict:
    """Eigenvalues (1/s) per modal speed and the unbalance response, in the layout of the ROSS script."""
    drive = Drive(system, basis)
    T0 = drive.scales.time
    modal = {}
    for rpm in MODAL_RPM:
        md = drive.modes(60, rpm=rpm)
        lam = md.eigenvalues[~md.rigid] / T0
        modal[str(rpm)] = lam[(np.abs(lam.imag) > 0) & (np.abs(lam.imag) < 2 * math.pi * FMAX_HZ)]  # oscillating modes
    res = unbalance_response(drive, Unbalance(U_AMOUNT, disk=unbalance_disk), UNB_RPM)
    disks = {d.name: res.stations[d.name] for d in system.disks}
    return {"modal": modal, "disks": disks, "bearings": res.bearing_forces_N}


ROSS_SCRIPT = textwrap.dedent(
    """
    import json, sys, warnings
    warnings.filterwarnings("ignore")
    import numpy as np
    import ross as rs
    spec = json.loads(sys.argv[1])
    E, G, RHO = spec["E"], spec["G"], spec["rho"]
    steel = rs.Material(name="cmp_steel", rho=RHO, E=E, G_s=G)
    table = [v * np.pi / 30 for v in spec["table_rpm"]]
    names = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")

    def bearing(n, tag):
        a, b = spec["brg"][tag]
        kw = {k: [x, y] for k, x, y in zip(names, a, b)}
        return rs.BearingElement(n=n, speed=table, **kw)  # against journal speed (ROSS: frequency= is whirl frequency)

    alpha, beta = spec["rayleigh"]
    timo = spec.get("timoshenko", False)

    def shaft(length, d, n):
        return [rs.ShaftElement(length / n, idl=0.0, odl=d, material=steel, shear_effects=timo, rotary_inertia=timo, gyroscopic=timo,
                                alpha=alpha, beta=beta) for _ in range(n)]

    def build(refine):
        if spec["case"].startswith("single"):
            s = spec["single"]; n = s["N"] * refine
            m, i_d, i_p = s["disk"]
            rotor = rs.Rotor(shaft(s["L"], s["d"], n), [rs.DiskElement(n=round(s["x"] / s["L"] * n), m=m, Id=i_d, Ip=i_p)],
                             [bearing(0, "A"), bearing(n, "B")])
            return rotor, {"disk": round(s["x"] / s["L"] * n)}, {"shaft.left": (0, "A", 1.0), "shaft.right": (n, "B", 1.0)}
        s = spec["spur"]; le = s["le"] / refine
        n1, n2 = round(s["L1"] / le), round(s["L2"] / le)
        k1, k2 = round(s["a"] / le), round(s["b"] / le)
        g1, g2 = spec["gear1"], spec["gear2"]
        t1, t2 = spec["teeth"]
        gear1 = rs.GearElement(n=k1, m=g1[0], Id=g1[1], Ip=g1[2], n_teeth=t1, base_diameter=2 * g1[3], pr_angle=0.0)
        gear2 = rs.GearElement(n=k2, m=g2[0], Id=g2[1], Ip=g2[2], n_teeth=t2, base_diameter=2 * g2[3], pr_angle=0.0)
        r1 = rs.Rotor(shaft(s["L1"], s["d"], n1), [gear1], [bearing(0, "A"), bearing(n1, "B")])
        r2 = rs.Rotor(shaft(s["L2"], s["d"], n2), [gear2], [bearing(0, "B"), bearing(n2, "A")])
        mr = rs.MultiRotor(r1, r2, coupled_nodes=(k1, k2), gear_mesh_stiffness=s["km"], orientation_angle=0.0, position="above")
        off = n1 + 1  # the driven rotor's nodes follow the driving rotor's
        r = t1 / t2  # journal speed of shaft 2 per unit speed of shaft 1
        return mr, {"gear1": k1, "gear2": off + k2}, {"shaft1.left": (0, "A", 1.0), "shaft1.right": (n1, "B", 1.0),
                                                        "shaft2.left": (off, "B", r), "shaft2.right": (off + n2, "A", r)}

    def coeffs(tag, w):
        a, b = spec["brg"][tag]
        t = min(max(w / table[1], 0.0), 1.0)
        v = [x + t * (y - x) for x, y in zip(a, b)]
        return np.array([[v[0], v[1]], [v[2], v[3]]]), np.array([[v[4], v[5]], [v[6], v[7]]])

    out = {}
    for refine in spec.get("refine", (1, 2)):
        rotor, disks, brgs = build(refine)
        ndof = rotor.number_dof
        modal = {}
        for rpm in spec["modal_rpm"]:
            r = rotor.run_modal(speed=rpm * np.pi / 30, num_modes=200, sparse=False)
            ev = np.asarray(r.evalues)
            ev = ev[(ev.imag > 1e-6) & (ev.imag < 2 * np.pi * spec["fmax_hz"] * 1.5)]
            modal[str(rpm)] = [[float(x.real), float(x.imag)] for x in ev]
        w = np.array(spec["unb_rpm"]) * np.pi / 30
        resp = rotor.run_unbalance_response(disks[spec["unbalance_disk"]], spec["amount"], 0.0, w)
        fr = np.asarray(resp.forced_resp)
        dk = {name: [[fr[ndof * k + j].real.tolist(), fr[ndof * k + j].imag.tolist()] for j in (0, 1)] for name, k in disks.items()}
        bf = {}
        for name, (k, tag, r) in brgs.items():
            xy = np.array([fr[ndof * k], fr[ndof * k + 1]])
            # (K + iωC)·w with the coefficients at the journal's speed, ω the unbalance frequency
            F = np.array([(lambda kc: (kc[0] + 1j * wi * kc[1]) @ xy[:, i])(coeffs(tag, r * wi)) for i, wi in enumerate(w)]).T
            bf[name] = [[F[j].real.tolist(), F[j].imag.tolist()] for j in (0, 1)]
        out[str(refine)] = {"modal": modal, "disks": dk, "bearings": bf}
    print(json.dumps(out))
    """
)


def ross_available() -> bool:
    return (VENV / "bin" / "python").exists()


def _spec(case: str, unbalance_disk: str) -> dict:
    if case == "single_timoshenko":
        # ROSS's Timoshenko element converges like h² (not h⁴): three meshes, the order observed
        return _spec("single", unbalance_disk) | {"case": case, "single": SINGLE_T, "timoshenko": True, "refine": [1, 2, 4]}
    return {"case": case, "rayleigh": list(RAYLEIGH if case == "single_rayleigh" else (0.0, 0.0)), "E": E, "G": G, "rho": RHO, "table_rpm": list(TABLE_RPM), "brg": BRG, "modal_rpm": list(MODAL_RPM),
            "unb_rpm": list(UNB_RPM), "fmax_hz": FMAX_HZ, "amount": U_AMOUNT, "unbalance_disk": unbalance_disk,
            "single": SINGLE, "spur": SPUR, "gear1": GEAR1, "gear2": GEAR2, "teeth": TEETH}  # fmt: skip


def ross_raw(case: str, unbalance_disk: str) -> dict:
    """ROSS's results on N and 2N elements (JSON: complex numbers as [re, im] lists)."""
    py = VENV / "bin" / "python"
    res = subprocess.run(
        [str(py), "-c", ROSS_SCRIPT, json.dumps(_spec(case, unbalance_disk))], check=False, capture_output=True, text=True
    )
    if res.returncode != 0:
        raise RuntimeError("ROSS run failed:\n" + res.stderr[-3000:])
    return json.loads(res.stdout.strip().splitlines()[-1])


def ross_results(raw: dict) -> dict:
    """ROSS's results Richardson-extrapolated from N and 2N elements (same layout as drivedyn_results);
    with a third mesh (4N: the Timoshenko case) from 2N and 4N at order 2 (see observed_order)."""

    def cplx(a):
        return np.asarray(a[0]) + 1j * np.asarray(a[1])

    factor = 3.0 if "4" in raw else 15.0  # 2^p − 1

    def rich(a, b):
        return b + (b - a) / factor

    coarse, fine = (raw["2"], raw["4"]) if "4" in raw else (raw["1"], raw["2"])
    modal = {}
    for rpm, lf in fine["modal"].items():
        lf = np.array([complex(*x) for x in lf])
        lc = np.array([complex(*x) for x in coarse["modal"][rpm]])
        near = np.array([lc[np.argmin(np.abs(lc - x))] for x in lf])  # same root, coarse mesh
        modal[rpm] = rich(near, lf)
    out = {"modal": modal}
    for key in ("disks", "bearings"):
        out[key] = {n: np.array([rich(cplx(coarse[key][n][j]), cplx(fine[key][n][j])) for j in (0, 1)]) for n in fine[key]}
    return out


def observed_order(raw: dict) -> np.ndarray:
    """Convergence order p = log2((f_N − f_2N)/(f_2N − f_4N)) of ROSS's damped frequencies (three meshes)."""
    out = []
    for rpm, lf in raw["4"]["modal"].items():
        for x in (complex(*v) for v in lf):
            f = [min((complex(*v) for v in raw[k]["modal"][rpm]), key=lambda y, x=x: abs(y - x)).imag for k in ("1", "2")] + [x.imag]
            out.append(math.log2((f[0] - f[1]) / (f[1] - f[2])))
    return np.array(out)


def compare(dd: dict, ross: dict) -> dict:
    """Largest relative differences: damped frequencies, log decs (absolute), response and load amplitudes and phases."""
    f_err, d_err, rows = 0.0, 0.0, []
    for rpm, lam in dd["modal"].items():
        lr = ross["modal"][rpm]
        for x in lam:
            y = lr[np.argmin(np.abs(lr - x))]
            fe = abs(y.imag / x.imag - 1)
            de = abs(-2 * math.pi * (y.real / y.imag - x.real / x.imag))
            f_err, d_err = max(f_err, fe), max(d_err, de)
            rows.append(
                (
                    float(rpm),
                    x.imag / (2 * math.pi),
                    -2 * math.pi * x.real / x.imag,
                    y.imag / (2 * math.pi),
                    -2 * math.pi * y.real / y.imag,
                )
            )

    def field(key):
        amp, ph = 0.0, 0.0
        for n, a in dd[key].items():
            b = ross[key][n]
            scale = np.abs(b).max()
            amp = max(amp, float(np.max(np.abs(a - b)) / scale))  # relative to the largest amplitude of the curve
            big = np.abs(b) > 1e-3 * scale
            ph = max(ph, float(np.degrees(np.max(np.abs(np.angle(a[big] / b[big]))))) if big.any() else 0.0)
        return amp, ph

    ua, up = field("disks")
    ba, bp = field("bearings")
    return {"frequency": f_err, "log_dec": d_err, "response": ua, "response_phase_deg": up, "bearing_load": ba,
            "bearing_phase_deg": bp, "rows": rows}  # fmt: skip


CASES = {"single": (single_system, "disk"), "geared": (geared_system, "gear1"),
         "single_rayleigh": (lambda: single_system(RAYLEIGH), "disk"), "single_timoshenko": (lambda: single_system(timoshenko=True), "disk")}  # fmt: skip
REFERENCE = Path(__file__).resolve().parent.parent / "tests" / "data" / "ross_rotordynamics.json"


def run_case(case: str, raw: dict | None = None, basis: BasisSizes = BasisSizes(18, 14)) -> dict:  # noqa: B008
    """Compare drivedyn with ROSS on ``case``; ``raw``: stored ROSS results (default: run ROSS now)."""
    build, disk = CASES[case]
    raw = ross_raw(case, disk) if raw is None else raw
    return compare(drivedyn_results(build(), basis, disk), ross_results(raw))


def main() -> None:
    if not ross_available():
        raise SystemExit(f"no ROSS venv at {VENV} (run benchmarks/ross_single_shaft.py once to create it)")
    save = "--save" in sys.argv
    stored = {}
    for case in [a for a in sys.argv[1:] if a != "--save"] or list(CASES):
        raw = ross_raw(case, CASES[case][1])
        stored[case] = {"spec": _spec(case, CASES[case][1]), "ross": raw}
        c = run_case(case, raw)
        print(f"{case}: damped modes below {FMAX_HZ:g} Hz at {', '.join(f'{r:g}' for r in MODAL_RPM)} rpm")
        print(f"  {'rpm':>6} {'f_d drivedyn (Hz)':>18} {'log dec':>10} {'f_d ROSS (Hz)':>16} {'log dec':>10}")
        for rpm, f1, d1, f2, d2 in c["rows"]:
            print(f"  {rpm:>6.0f} {f1:>18.8f} {d1:>10.6f} {f2:>16.8f} {d2:>10.6f}")
        print(f"  max relative difference: damped frequency {c['frequency']:.1e}, log dec {c['log_dec']:.1e} (absolute)")
        print(f"  unbalance response {len(UNB_RPM)} speeds {UNB_RPM[0]:g}-{UNB_RPM[-1]:g} rpm: amplitude {c['response']:.1e} "
              f"(of the peak), phase {c['response_phase_deg']:.1e} deg; bearing loads {c['bearing_load']:.1e}, phase {c['bearing_phase_deg']:.1e} deg")  # fmt: skip
    if save:  # the ROSS reference of tests/test_ross.py (written whole, then moved: safe to interrupt)
        version = subprocess.run([str(VENV / "bin" / "python"), "-c", "import ross; print(ross.__version__)"], check=True,
                                 capture_output=True, text=True).stdout.strip().splitlines()[-1]  # fmt: skip
        old = json.loads(REFERENCE.read_text()) if REFERENCE.exists() else {}
        data = {"ross_version": version, "cases": old.get("cases", {}) | stored}
        REFERENCE.parent.mkdir(parents=True, exist_ok=True)
        tmp = REFERENCE.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(data))
        tmp.replace(REFERENCE)
        print(f"ROSS {version} reference written to {REFERENCE}")


if __name__ == "__main__":
    main()
