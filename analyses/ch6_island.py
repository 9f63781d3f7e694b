"""Run the study `wtcontrol.studies.ch6_island` from the source tree (see its docstring)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("wtcontrol.studies.ch6_island", run_name="__main__")
