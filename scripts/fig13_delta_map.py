"""Regenerate the paper's Fig. 13, <dT/ds, p - r> over initial configurations.

Usage: python scripts/fig13_delta_map.py [--out DIR] [--duration SECONDS]
"""

import argparse

from pathctl.reproduce import reproduce_group

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="pathctl-reproduce", help="output folder")
parser.add_argument("--duration", type=float, help="shorten the runs to this many seconds")
args = parser.parse_args()
for path in reproduce_group("map", args.out, duration=args.duration).values():
    print(path)
