"""Write networks/reference/*.csv: the benchmark reference waveforms that
`vesselnet bench boileau` compares with, in our own trimmed format.

Source: the 1-D finite-volume reference solutions of Boileau et al. 2015 (Int J Numer Meth
Biomed Eng 31:e02732, doi:10.1002/cnm.2732, supplementary material "NumData"), read from
../shared/data_raw/INSIGNEO_openBF/validation (whitespace-separated: t [s], P [kPa],
Q [mL/s], dr [mm], ...).  Kept: the last full cardiac cycle of each run, shifted to start
at t = 0 (the same cycle `--data` reads: bench.reference_cycle), as t [s], P [Pa], Q [m^3/s].

    python networks/tools/make_references.py [--data ../shared]
"""
import argparse
from pathlib import Path

import numpy as np

from vesselnet.app.bench import reference_cycle

ROOT = Path(__file__).resolve().parents[2]
FV = "data_raw/INSIGNEO_openBF/validation"
# name: (benchmark, site, file, period [s])
REFERENCES = {
    "boileau2015_B2_midpoint": ("benchmark 2, common carotid artery", "midpoint",
                                f"{FV}/cca/cca_ref/FV_carotid.dat", 1.1),
    "boileau2015_B4_aorta_mid": ("benchmark 4, aortic bifurcation", "aorta midpoint",
                                 f"{FV}/ibif/ibif_ref/FV_aorta-bif.dat", 1.1),
    "boileau2015_B4_junction": ("benchmark 4, aortic bifurcation", "junction (distal end of the aorta)",
                                f"{FV}/ibif/ibif_ref/FV_aorta_bif-bif.dat", 1.1),
    "boileau2015_B4_iliac_mid": ("benchmark 4, aortic bifurcation", "iliac midpoint",
                                 f"{FV}/ibif/ibif_ref/FV_iliac-bif.dat", 1.1),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(ROOT.parent / "shared"), help="folder holding data_raw/")
    a = ap.parse_args()
    out = ROOT / "networks" / "reference"
    out.mkdir(exist_ok=True)
    for name, (bench, site, rel, period) in REFERENCES.items():
        t, P, Q, t0 = reference_cycle(Path(a.data) / rel, period, with_start=True)
        head = (f"Boileau et al. 2015, doi:10.1002/cnm.2732, {bench}: 1-D finite-volume reference "
                f"solution at the {site}\n"
                f"the last full cycle of the published run (from t = {t0:.4g} s), shifted to t = 0; "
                f"period {period} s\n"
                f"t [s], P [Pa], Q [m^3/s]")
        np.savetxt(out / f"{name}.csv", np.column_stack([t, P, Q]), delimiter=",",
                   fmt=["%.4f", "%.8g", "%.8g"], header=head)
        print(out / f"{name}.csv", len(t), "samples")


if __name__ == "__main__":
    main()
