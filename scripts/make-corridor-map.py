#!/usr/bin/env python3
"""Writes the bundled corridor map data/maps/corridor.pgm (+ corridor.yaml), in the ROS map_server
format.

The map covers x in [-1, 11] m, y in [-1, 7] m at 0.05 m per cell (240 x 160 cells, origin
[-1, -1, 0]), all of it occupied but an L-shaped corridor 1.2 m wide:

    leg 1   y in [-0.6, 0.6]   from x = -0.6 to x = 9.6   (10.2 m along x)
    leg 2   x in [8.4, 9.6]    from y = -0.6 to y = 6.6   (the bend at its bottom, 7.2 m along y)

The `corridor` mission (docs/navigation.md) starts at (0, 0) facing along leg 1 and ends at
(9, 6) near the end of leg 2; its obstacles (circles in the mission, not in the map) stand in
both legs, alternately on either side. Black is occupied, white free.
Usage: scripts/make-corridor-map.py [OUT_DIR]   (default data/maps)
"""
import sys

from map_grid import FREE, OCC, Grid, out_dir


def main():
    grid = Grid(240, 160, 0.05, -1.0, -1.0, OCC)
    grid.fill(-0.6, 9.6, -0.6, 0.6, FREE)  # leg 1
    grid.fill(8.4, 9.6, -0.6, 6.6, FREE)  # leg 2

    grid.write(out_dir(sys.argv), "corridor",
               "the corridor of the ugv mission set 'corridor' (scripts/make-corridor-map.py)",
               "The corridor map of the mission set 'corridor' (written by scripts/make-corridor-map.py).")


if __name__ == "__main__":
    main()
