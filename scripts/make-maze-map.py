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
import os
import sys

RES = 0.05
X0, Y0 = -1.0, -1.0
W, H = 160, 120
FREE, OCC, UNKNOWN = 254, 0, 205


def cell(x, y):
    return int(round((x - X0) / RES)), int(round((y - Y0) / RES))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "data", "maps")
    grid = [[FREE] * W for _ in range(H)]  # grid[j][i], j = 0 the bottom row

    def fill(x_lo, x_hi, y_lo, y_hi, value):
        i0, j0 = cell(x_lo, y_lo)
        i1, j1 = cell(x_hi, y_hi)
        for j in range(max(0, j0), min(H, j1)):
            for i in range(max(0, i0), min(W, i1)):
                grid[j][i] = value

    t = 0.1
    fill(-1.0, 7.0, -1.0, -1.0 + t, OCC)  # outer walls
    fill(-1.0, 7.0, 5.0 - t, 5.0, OCC)
    fill(-1.0, -1.0 + t, -1.0, 5.0, OCC)
    fill(7.0 - t, 7.0, -1.0, 5.0, OCC)
    fill(1.0 - t / 2, 1.0 + t / 2, -1.0, 3.5, OCC)  # wall A
    fill(3.0 - t / 2, 3.0 + t / 2, 0.5, 5.0, OCC)  # wall B
    fill(5.0 - t / 2, 5.0 + t / 2, -1.0, 3.5, OCC)  # wall C
    fill(3.5, 4.5, 2.0, 3.0, UNKNOWN)

    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "maze.pgm"), "wb") as f:
        f.write(b"P5\n# the maze of the ugv mission set 'maze' (scripts/make-maze-map.py)\n")
        f.write(f"{W} {H}\n255\n".encode())
        for j in reversed(range(H)):  # the image's top row is the map's last
            f.write(bytes(grid[j]))
    with open(os.path.join(out, "maze.yaml"), "w") as f:
        f.write("# The maze map of the mission set 'maze' (written by scripts/make-maze-map.py).\n")
        f.write("image: maze.pgm\nresolution: 0.05\norigin: [-1.0, -1.0, 0.0]\n")
        f.write("negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")


if __name__ == "__main__":
    main()
