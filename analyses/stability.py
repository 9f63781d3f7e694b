"""Run the study `wtcontrol.studies.stability` from the source tree (see its docstring)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("wtcontrol.studies.stability", run_name="__main__")
