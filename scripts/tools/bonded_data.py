"""Write ``bonded.data`` for a hand run of ``lammps_inputs/waves.lmp`` with ``-var network bonds``.

Usage: ``python scripts/tools/bonded_data.py results/<name>/packings/<id> [out.data]`` — the packing folder
(its ``packing.h5`` and ``packing.data``); writes ``bonded.data`` (a bond at every contact) in the
current folder unless ``out.data`` is given (:func:`grainsound.packing.data.write_bonded_data`).
"""
import sys
from pathlib import Path

from grainsound.packing.data import write_bonded_data

if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    folder = Path(sys.argv[1])
    out = Path(sys.argv[2]) if len(sys.argv) == 3 else Path("bonded.data")
    n = write_bonded_data(folder / "packing.h5", folder / "packing.data", out)
    print(f"{out}: {n} bonds")
