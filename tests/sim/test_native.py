"""sim.native keeps its compiled libraries in a per-process folder and removes it at exit."""

import subprocess
import sys
from pathlib import Path


def test_the_native_folder_is_removed_when_its_process_exits():
    code = ("import os, sys\n"
            "from wheeliekit.sim import native\n"
            "folder = native._folder()\n"
            "(folder / 'x.so').write_text('')\n"
            "if os.fork() == 0:\n"  # a forked child's exit must not remove its parent's folder
            "    sys.exit(0)\n"
            "os.wait()\n"
            "print(folder, folder.exists())\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    path, existed_after_child = done.stdout.split()
    assert existed_after_child == "True"
    assert not Path(path).exists()
