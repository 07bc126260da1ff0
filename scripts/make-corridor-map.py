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
import os
import sys

RES = 0.05
X0, Y0 = -1.0, -1.0
W, H = 240, 160
FREE, OCC = 254, 0


def cell(x, y):
    return int(round((x - X0) / RES)), int(round((y - Y0) / RES))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "data", "maps")
    grid = [[OCC] * W for _ in range(H)]  # grid[j][i], j = 0 the bottom row

    def fill(x_lo, x_hi, y_lo, y_hi, value):
        i0, j0 = cell(x_lo, y_lo)
        i1, j1 = cell(x_hi, y_hi)
        for j in range(max(0, j0), min(H, j1)):
            for i in range(max(0, i0), min(W, i1)):
                grid[j][i] = value

    fill(-0.6, 9.6, -0.6, 0.6, FREE)  # leg 1
    fill(8.4, 9.6, -0.6, 6.6, FREE)  # leg 2

    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "corridor.pgm"), "wb") as f:
        f.write(b"P5\n# the corridor of the ugv mission set 'corridor' (scripts/make-corridor-map.py)\n")
        f.write(f"{W} {H}\n255\n".encode())
        for j in reversed(range(H)):  # the image's top row is the map's last
            f.write(bytes(grid[j]))
    with open(os.path.join(out, "corridor.yaml"), "w") as f:
        f.write("# The corridor map of the mission set 'corridor' (written by scripts/make-corridor-map.py).\n")
        f.write("image: corridor.pgm\nresolution: 0.05\norigin: [-1.0, -1.0, 0.0]\n")
        f.write("negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")


if __name__ == "__main__":
    main()
