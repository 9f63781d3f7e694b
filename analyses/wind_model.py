"""Run the study `wtcontrol.studies.wind_model` from the source tree (see its docstring)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("wtcontrol.studies.wind_model", run_name="__main__")
