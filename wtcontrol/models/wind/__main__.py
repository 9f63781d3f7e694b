"""``python -m wtcontrol.models.wind regenerate [--out DIR] [NAME ...]``: write the reference
series regenerated from their seeds (:func:`wtcontrol.models.wind.reference.regenerate_reference`)
into DIR (default: the current folder)."""

import sys

from .reference import _main

if __name__ == "__main__":
    raise SystemExit(_main(sys.argv[1:]))
