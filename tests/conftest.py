import os
import shutil
import tempfile

os.environ.setdefault("MPLBACKEND", "Agg")

# The finished case results of this test session are kept in a folder of its own
# (wtcontrol.runtime.results): a test that counts the cases it ran must not find the
# results of an earlier session of the same code in the user cache.  Set before any
# wtcontrol import, in the controlling process, so that xdist's workers and every
# subprocess a test starts inherit it.
_RESULTS_OWNED = "WTCONTROL_RESULT_DIR" not in os.environ
if _RESULTS_OWNED:
    os.environ["WTCONTROL_RESULT_DIR"] = tempfile.mkdtemp(prefix="wtcontrol-test-results-")


def pytest_unconfigure(config):
    if _RESULTS_OWNED and not hasattr(config, "workerinput"):
        shutil.rmtree(os.environ["WTCONTROL_RESULT_DIR"], ignore_errors=True)
