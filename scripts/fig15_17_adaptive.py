"""Regenerate the paper's Figs. 15-17, adaptive against non-adaptive.

Usage: python scripts/fig15_17_adaptive.py [--out DIR] [--duration SECONDS]
"""

from pathctl.app.reproduce import group_main

group_main("adaptive", __doc__)
