import os
import subprocess
import sys

os.environ.setdefault("MPLBACKEND", "Agg")

#: the background warm-up of the session (None: not started)
_WARM_UP: subprocess.Popen | None = None

_WARM_UP_CODE = (
    "import sys\n"
    "from horolab.processes import exit_with_parent\n"
    "exit_with_parent(int(sys.argv[1]))\n"
    "from horolab.cli import main\n"
    "main(['warm-up', '--workers', '1'])\n"
)


def pytest_sessionstart(session):
    """With a spare core, compile horolab's kernels in a second process while the tests
    run (``horolab warm-up``, its steps one after another): a test that needs a kernel
    then loads it from numba's disk cache, or compiles it itself if it comes first.
    Nothing a test sees changes (the same machine code either way, and no test relies on
    a cold cache); on a fresh clone, whose tests would otherwise compile every kernel on
    one core, the suite takes less time. ``HOROLAB_TEST_WARM_UP=0`` turns it off."""
    global _WARM_UP
    from horolab.processes import available_cores

    off = os.environ.get("HOROLAB_TEST_WARM_UP", "1") == "0"
    if off or available_cores() < 2 or "PYTEST_XDIST_WORKER" in os.environ:
        return
    _WARM_UP = subprocess.Popen(
        [sys.executable, "-c", _WARM_UP_CODE, str(os.getpid())],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def pytest_sessionfinish(session, exitstatus):
    """The background warm-up ends with the session (it also ends if this process dies)."""
    if _WARM_UP is not None and _WARM_UP.poll() is None:
        _WARM_UP.terminate()
        try:
            _WARM_UP.wait(10)
        except subprocess.TimeoutExpired:
            _WARM_UP.kill()
