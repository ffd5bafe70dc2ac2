#!/usr/bin/env python3
"""Simulate a vertical jump: the same as ``jumpbot jump`` (all its options apply).

python scripts/jump.py --height 0.10 --out out/jump
"""

import sys

from jumpbot_pin.cli import main

if __name__ == "__main__":
    sys.exit(main(["jump", *sys.argv[1:]]))
