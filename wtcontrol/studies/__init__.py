"""One script per thesis study; each has ``main(quick=False, out=...)``."""
