"""``python -m swebench``: the command line."""

import sys

from swebench.cli.main import main

# Guarded: worker processes of `swebench run -j N` may import this module.
if __name__ == "__main__":
    sys.exit(main())
