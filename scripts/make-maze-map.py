#!/usr/bin/env python3
"""Writes the bundled maze map data/maps/maze.pgm (+ maze.yaml), in the ROS map_server format.

The maze covers x in [-1, 7] m, y in [-1, 5] m at 0.05 m per cell (160 x 120 cells, origin
[-1, -1, 0]): an outer wall and three inner walls 0.1 m thick that leave one route from the
start (0, 0) to the goal (6, 0) of the `maze` mission (docs/navigation.md):

    wall A  x = 1   from the bottom up to y = 3.5   (the way on: over its top, 1.5 m wide)
    wall B  x = 3   from y = 0.5 up to the top      (the way on: under it)
    wall C  x = 5   from the bottom up to y = 3.5   (over its top)

Corridors are 2 m wide. A 1 m x 1 m block of unknown cells (grey) sits in the corridor
between walls B and C at x in [3.5, 4.5], y in [2, 3]: the planner may cross it
(allow_unknown), the collision check does not see it. Black is occupied, white free.
Usage: scripts/make-maze-map.py [OUT_DIR]   (default data/maps)
"""
import sys

from map_grid import FREE, OCC, UNKNOWN, Grid, out_dir


def main():
    grid = Grid(160, 120, 0.05, -1.0, -1.0, FREE)
    t = 0.1
    grid.fill(-1.0, 7.0, -1.0, -1.0 + t, OCC)  # outer walls
    grid.fill(-1.0, 7.0, 5.0 - t, 5.0, OCC)
    grid.fill(-1.0, -1.0 + t, -1.0, 5.0, OCC)
    grid.fill(7.0 - t, 7.0, -1.0, 5.0, OCC)
    grid.fill(1.0 - t / 2, 1.0 + t / 2, -1.0, 3.5, OCC)  # wall A
    grid.fill(3.0 - t / 2, 3.0 + t / 2, 0.5, 5.0, OCC)  # wall B
    grid.fill(5.0 - t / 2, 5.0 + t / 2, -1.0, 3.5, OCC)  # wall C
    grid.fill(3.5, 4.5, 2.0, 3.0, UNKNOWN)

    grid.write(out_dir(sys.argv), "maze",
               "the maze of the ugv mission set 'maze' (scripts/make-maze-map.py)",
               "The maze map of the mission set 'maze' (written by scripts/make-maze-map.py).")


if __name__ == "__main__":
    main()
