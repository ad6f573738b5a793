"""Regenerate the paper's Figs. 5-9, singularity on the path.

Usage: python scripts/fig05_09_on_path.py [--out DIR] [--duration SECONDS]
"""

from pathctl.app.reproduce import group_main

group_main("on-path", __doc__)
