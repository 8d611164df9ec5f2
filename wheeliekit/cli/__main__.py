import sys

from wheeliekit.cli import main

sys.exit(main())
