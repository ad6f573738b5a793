"""Regenerate the paper's Fig. 13, <dT/ds, p - r> over initial configurations.

Usage: python scripts/fig13_delta_map.py [--out DIR] [--duration SECONDS]
"""

from pathctl.app.reproduce import group_main

group_main("map", __doc__)
