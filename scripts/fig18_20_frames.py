"""Regenerate the paper's Figs. 18-20, the frames along the helix and their quaternions.

Usage: python scripts/fig18_20_frames.py [--out DIR] [--duration SECONDS]
"""

from pathctl.app.reproduce import group_main

group_main("frames", __doc__)
