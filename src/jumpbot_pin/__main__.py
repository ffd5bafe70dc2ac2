"""``python -m jumpbot_pin`` is the ``jumpbot`` command."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
