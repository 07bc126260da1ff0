"""A map_server occupancy grid drawn with axis-aligned rectangles and written as PGM + YAML
(the bundled maps: scripts/make-maze-map.py, scripts/make-corridor-map.py)."""
import os

FREE, OCC, UNKNOWN = 254, 0, 205


class Grid:
    """W x H cells of `res` metres from the world point (x0, y0), all `value` at first."""

    def __init__(self, width, height, res, x0, y0, value):
        self.width, self.height, self.res, self.x0, self.y0 = width, height, res, x0, y0
        self.cells = [[value] * width for _ in range(height)]  # cells[j][i], j = 0 the bottom row

    def cell(self, x, y):
        return int(round((x - self.x0) / self.res)), int(round((y - self.y0) / self.res))

    def fill(self, x_lo, x_hi, y_lo, y_hi, value):
        i0, j0 = self.cell(x_lo, y_lo)
        i1, j1 = self.cell(x_hi, y_hi)
        for j in range(max(0, j0), min(self.height, j1)):
            for i in range(max(0, i0), min(self.width, i1)):
                self.cells[j][i] = value

    def write(self, out_dir, name, pgm_comment, yaml_comment):
        """OUT_DIR/NAME.pgm (its top row the map's last) and OUT_DIR/NAME.yaml."""
        os.makedirs(out_dir, exist_ok=True)
        with open(os.path.join(out_dir, name + ".pgm"), "wb") as f:
            f.write(b"P5\n# " + pgm_comment.encode() + b"\n")
            f.write(f"{self.width} {self.height}\n255\n".encode())
            for j in reversed(range(self.height)):
                f.write(bytes(self.cells[j]))
        with open(os.path.join(out_dir, name + ".yaml"), "w") as f:
            f.write(f"# {yaml_comment}\n")
            f.write(f"image: {name}.pgm\nresolution: {self.res}\n")
            f.write(f"origin: [{self.x0}, {self.y0}, 0.0]\n")
            f.write("negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")


def out_dir(argv):
    """The output folder: argv[1], else data/maps of the source tree."""
    return argv[1] if len(argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "data", "maps")
