"""``python -m wheeliekit``: the command line with the interpreter's ordinary exit, so that tools that
wrap a module run (``python -m cProfile -m wheeliekit``, coverage) finish their own work; the installed
``wheeliekit`` program is ``cli.run``, which skips the interpreter's teardown."""

import sys

from wheeliekit.cli import main

sys.exit(main())
