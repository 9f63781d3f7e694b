"""``python -m wtcontrol.studies.stability [--quick] [--out DIR] [--workers N]``: run the study."""

import argparse

from . import __doc__ as _DOC
from . import main

if __name__ == "__main__":
    ap = argparse.ArgumentParser(prog="python -m wtcontrol.studies.stability",
                                 description=_DOC.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="the quick grid (8 and 13 m/s at 3.3 deg), 60-s runs, one sweep")
    ap.add_argument("--out", default="results/stability", help="output folder")
    ap.add_argument("--workers", type=int, default=None,
                    help="worker processes (default: 2 for the full study, 1 for the quick)")
    args = ap.parse_args()
    main(quick=args.quick, out=args.out, workers=args.workers)
