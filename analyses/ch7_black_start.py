"""Run the study `wtcontrol.studies.ch7_black_start` from the source tree (see its docstring)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("wtcontrol.studies.ch7_black_start", run_name="__main__")
