"""Regenerate the paper's Figs. 10-12 and 14, singularity moved off the path.

Usage: python scripts/fig10_14_off_path.py [--out DIR] [--duration SECONDS]
"""

from pathctl.app.reproduce import group_main

group_main("off-path", __doc__)
