"""Regenerate the paper's Figs. 10-12 and 14, singularity moved off the path.

Usage: python scripts/fig10_14_off_path.py [--out DIR] [--duration SECONDS]
"""

import argparse

from pathctl.reproduce import reproduce_group

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="pathctl-reproduce", help="output folder")
parser.add_argument("--duration", type=float, help="shorten the runs to this many seconds")
args = parser.parse_args()
for path in reproduce_group("off-path", args.out, duration=args.duration).values():
    print(path)
