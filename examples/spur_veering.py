"""Veering of the spur pair's mesh-coupled modes as the torsional rigidity of shaft 1 grows.

    python examples/spur_veering.py

The Chapter 2 drive (Table 2.3) with K1 = G1·J1/(E1·Isy1) swept from 0.8 to 2.2.  Modes are
followed by their shapes (MAC), not by their order, and named by their number at the nominal
K1 = 1.36.  The dissertation (§2.5.1, Fig. 2.7) reports that modes 22 and 26 veer: as K1 grows
from 1.40 to 2.02 mode 26 becomes a combined torsional–mesh mode and mode 22 takes over its
character.  Writes

* ``spur_veering.png`` — frequencies of modes 2…28 against K1 coloured by each mode's dominant strain
  energy, modes 20, 22, 26 bold, the veerings marked at their closest approach, energy bars of mode 22
  and 26 either side of it;
* ``spur_veering_energy.png`` — the shaft-1 torsion energy of modes 22 and 26 along the sweep;
* ``spur_veering.csv`` — every mode at every K1 (tracked branch, Hz, energy fractions).
"""

from __future__ import annotations

import numpy as np

import drivedyn as dd
from drivedyn.plot.sweep import plot_energies, plot_frequencies
from drivedyn.study.sweep import preset_factory, sweep


def main() -> None:
    k1 = np.linspace(0.8, 2.2, 36)
    res = sweep(preset_factory(dd.PRESETS["spur-ch2"]), "K1", k1, count=28, progress=False)
    print(res)  # summary: range, reference, veerings, frequencies at both ends

    veer = res.veerings_between(22, 26)
    if not veer:
        raise SystemExit("expected the 22-26 veering of Fig. 2.7")
    v = veer[0]
    lo, hi = res.exchange_interval(v)
    print(f"modes 22 and 26 veer: closest at K1 = {v.value:.3g} (gap {100 * v.relative_gap:.1f} % of their mean frequency); "
          f"they exchange character over K1 = {lo:.3g} … {hi:.3g} (the dissertation: 1.40 … 2.02)")  # fmt: skip

    plot_frequencies(res, branches=range(2, 29), highlight=(20, 22, 26), bars=[(22, lo), (26, lo), (22, hi), (26, hi)],
                     xlabel="K1 = G1·J1 / (E1·Isy1)", title="spur-ch2: modes against K1", path="spur_veering.png")  # fmt: skip
    plot_energies(res, (22, 26), "torsion_1", xlabel="K1", path="spur_veering_energy.png")
    res.to_dataframe().to_csv("spur_veering.csv")
    print("wrote spur_veering.png, spur_veering_energy.png, spur_veering.csv")


if __name__ == "__main__":
    main()
