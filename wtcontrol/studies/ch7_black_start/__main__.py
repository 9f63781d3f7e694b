"""``python -m wtcontrol.studies.ch7_black_start [--quick] [--out DIR]``: run the study."""

import argparse

from . import __doc__ as _DOC
from . import main

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=_DOC.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    main(quick=args.quick, out=args.out)
