#!/usr/bin/env python3
"""Write the repository's own DEM (mission_manager.demo.hills) as a GeoTIFF: the terrain
scenario's ground (config/terrain.yaml reads out/dem/hills.tif), made here rather than
downloaded. Usage: python scripts/make_dem.py [PATH]"""

from __future__ import annotations

import sys

from mission_manager.demo.hills import write_dem

if __name__ == "__main__":
    print(write_dem(sys.argv[1] if len(sys.argv) > 1 else "out/dem/hills.tif"))
