"""Long commands with stderr piped (a log, a CI job) say they are alive: a progress line within 10 s of
starting — stage, count done/total and elapsed seconds — for `fitting` and `sweep run`."""

import os
import queue
import signal
import subprocess
import sys
import threading
import time

import pytest

FIRST_LINE_S = 10.0


def _first_progress_line(argv, prefix, cwd):
    """(seconds to the first stderr line starting with ``prefix``, that line) of ``argv`` run with
    stderr piped; the process is killed then (or after 60 s)."""
    start = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "wheeliekit", *argv], cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    lines = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stderr], daemon=True).start()
    try:
        while time.monotonic() - start < 60.0:
            try:
                line = lines.get(timeout=1.0)
            except queue.Empty:
                if proc.poll() is not None:
                    break
                continue
            if line.startswith(prefix):
                return time.monotonic() - start, line.rstrip("\n")
        return None, None
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


@pytest.mark.parametrize("argv, prefix", [
    (["fitting", "--population", "--ramp", "4.8", "--curb", "0.10", "--torque-max", "60", "--out", "fit"],
     "wheeliekit: fitting: fitting "),
    (["sweep", "run", "quick", "--out", "study", "--workers", "1"], "wheeliekit: sweep run: "),
], ids=["fitting", "sweep-run"])
def test_a_progress_line_within_ten_seconds(tmp_path, argv, prefix):
    seconds, line = _first_progress_line(argv, prefix, tmp_path)
    print(f"{argv[0]}: first progress line after {seconds} s: {line!r}")
    assert seconds is not None and seconds <= FIRST_LINE_S, line
    assert line.endswith(" s)") and "/" in line  # the count done/total and the elapsed time
    assert line.split(": ", 2)[2].split(" ")[0] in ("fitting", "points")
