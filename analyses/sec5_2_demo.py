"""Run the study `wtcontrol.studies.sec5_2_demo` from the source tree (see its docstring)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("wtcontrol.studies.sec5_2_demo", run_name="__main__")
