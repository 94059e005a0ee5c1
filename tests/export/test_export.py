#!/usr/bin/python3
"""gpf export end to end: two tiny runs with a trajectory (walls with gravity, and a periodic box
without), exported to GSD and extended XYZ and read back by the field's own readers -- Debian's
python3-gsd (gsd.hoomd, and its pure-Python reader gsd.pygsd as a second opinion on the layout)
and python3-ase (ase.io, extended XYZ) -- and compared frame by frame with run.h5 read by h5py.
Also every error gpf export promises: one line, exit status 2 for a bad command line and 1 for a
run it cannot export, and no file written.

The motion: a fast channel whose disks cross the box several times between two frames, run twice
(recording never changes the physics): once with frames far apart, once with frames so close
that minimum-image increments unwrap them. The unwrapped positions (and their mean-square
displacement) of run.h5's image counts, of GSD's particles/image and of the extended XYZ's image
column must all be those of the close frames. And the data files of gpf plot read by numpy.

Run by ctest (test `export`) as: /usr/bin/python3 tests/export/test_export.py, with GPF_BINARY
naming the gpf binary.
"""
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np
import h5py
import gsd.hoomd
import gsd.pygsd
import ase.io

GPF = os.path.abspath(os.environ.get("GPF_BINARY", "build/gpf"))

WALLS = """name = "walls"
[system]
particles = 60
width = 9
area_fraction = 0.3
[collisions]
e_n = 0.9
[run]
warmup = 10
sample = 20
[output]
trajectory_every = 1
"""

# No gravity, periodic across the width: the box is periodic in both directions.
PERIODIC = """name = "periodic"
[system]
particles = 50
width = 8
area_fraction = 0.3
boundary_y = "periodic"
gravity = 0
[collisions]
e_n = 1
[run]
warmup = 5
sample = 10
[output]
trajectory_every = 0.5
"""

# Gravity-driven and nearly elastic: the flow speeds up to many box lengths between two frames.
FAST = """name = "fast"
[system]
particles = 120
width = 10
area_fraction = 0.3
seed = 5
[collisions]
e_n = 0.97
beta_w = 0.95
[run]
warmup = 200
sample = 400
[output]
trajectory_every = 8
"""
# The same run recorded 128 times as often; 1/16 is exact in binary, so every frame time of FAST
# is one of these.
FINE_EVERY = 1 / 16

# No trajectory at all.
NO_TRAJECTORY = """name = "plain"
[system]
particles = 40
width = 7
area_fraction = 0.3
[run]
warmup = 5
sample = 5
"""


def gpf(*args, cwd=None):
    return subprocess.run([GPF, *args], cwd=cwd, capture_output=True, text=True)


def stored(run_h5):
    """Every frame of run.h5: positions, velocities, steps, times, box and boundary."""
    with h5py.File(run_h5, "r") as f:
        p = f["particles/all"]
        box = p["box"]
        boundary = [b.decode() if isinstance(b, bytes) else b for b in box.attrs["boundary"]]
        return dict(position=p["position/value"][()], velocity=p["velocity/value"][()],
                    image=p["image/value"][()] if "image" in p else None,
                    step=p["position/step"][()], time=p["position/time"][()],
                    edges=box["edges"][()], boundary=boundary)


def unwrapped(ref):
    """run.h5's unwrapped positions: position + image * (L, W)."""
    return ref["position"] + ref["image"] * ref["edges"]


def unwrapped_by_increments(position, L, W, periodic_y):
    """Positions unwrapped from frame to frame by the minimum image (right only while no disk
    moves half a box between frames), and the largest increment."""
    d = np.diff(position, axis=0)
    d[..., 0] -= L * np.round(d[..., 0] / L)
    if periodic_y:
        d[..., 1] -= W * np.round(d[..., 1] / W)
    steps = np.concatenate([position[:1], d])
    return np.cumsum(steps, axis=0), np.abs(d).max()


def msd(r):
    """Mean-square displacement over all disks and time origins, for each lag of 1.. frames."""
    return np.array([np.mean(np.sum((r[lag:] - r[:-lag]) ** 2, axis=2))
                     for lag in range(1, len(r))])


class Export(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="gpf-test-export-")
        for name, text in (("walls", WALLS), ("periodic", PERIODIC), ("plain", NO_TRAJECTORY),
                           ("fast", FAST)):
            with open(os.path.join(cls.dir, name + ".toml"), "w") as f:
                f.write(text)
            r = gpf("run", name + ".toml", "--out", name, "--quiet", cwd=cls.dir)
            assert r.returncode == 0, r.stderr
        r = gpf("run", "fast.toml", "--out", "fast-fine", "--quiet", "--set",
                f"output.trajectory_every={FINE_EVERY}", cwd=cls.dir)
        assert r.returncode == 0, r.stderr

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def path(self, *parts):
        return os.path.join(self.dir, *parts)

    def export(self, *args):
        r = gpf("export", *args, cwd=self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        return r

    # -- GSD ------------------------------------------------------------------------------------

    def check_gsd(self, run, gsd_file, first=0, end=None):
        ref = stored(self.path(run, "run.h5"))
        L, W = ref["edges"]
        periodic_y = ref["boundary"][1] == "periodic"
        end = len(ref["step"]) if end is None else end
        n = ref["position"].shape[1]
        with gsd.hoomd.open(gsd_file, "rb") as traj:
            self.assertEqual(len(traj), end - first)
            for k, frame in enumerate(traj):
                j = first + k
                c = frame.configuration
                self.assertEqual(c.dimensions, 2)
                np.testing.assert_array_equal(c.box, np.float32([L, W, 0, 0, 0, 0]))
                self.assertEqual(c.step, ref["step"][j])
                self.assertEqual(frame.particles.N, n)
                self.assertEqual(frame.particles.types, ["disk"])
                np.testing.assert_array_equal(frame.particles.typeid, np.zeros(n))
                np.testing.assert_array_equal(frame.particles.diameter, np.ones(n))
                np.testing.assert_array_equal(frame.particles.mass, np.ones(n))
                pos = frame.particles.position.astype(np.float64)
                vel = frame.particles.velocity.astype(np.float64)
                self.assertEqual(pos.shape, (n, 3))
                # The box is centred: GSD = lab - (L/2, W/2), x wrapped into [-L/2, L/2).
                self.assertTrue(np.all(pos[:, 0] >= -L / 2) and np.all(pos[:, 0] < L / 2))
                self.assertTrue(np.all(np.abs(pos[:, 1]) <= W / 2))
                np.testing.assert_array_equal(pos[:, 2], 0)
                np.testing.assert_array_equal(vel[:, 2], 0)
                offset = frame.log["gpf/lab_offset"]
                np.testing.assert_array_equal(offset, [L / 2, W / 2])
                dx = pos[:, 0] + offset[0] - ref["position"][j, :, 0]
                dx -= L * np.round(dx / L)  # the minimum image: x is periodic
                dy = pos[:, 1] + offset[1] - ref["position"][j, :, 1]
                if periodic_y:
                    dy -= W * np.round(dy / W)
                # float32 positions: within half an ulp of the box edge's magnitude.
                tol = 4e-7 * max(L, W)
                self.assertLess(np.max(np.abs(dx)), tol)
                self.assertLess(np.max(np.abs(dy)), tol)
                np.testing.assert_allclose(vel[:, :2], ref["velocity"][j], rtol=1e-7, atol=1e-6)
                # HOOMD's unwrapped position, position + image * box, is run.h5's less the
                # offset (the centring wrap after rounding is made up for in the image).
                image = frame.particles.image
                np.testing.assert_array_equal(image[:, 2], 0)
                if not periodic_y:
                    np.testing.assert_array_equal(image[:, 1], 0)
                np.testing.assert_allclose(pos[:, :2] + image[:, :2] * [L, W] + offset,
                                           unwrapped(ref)[j], rtol=0, atol=tol)
                self.assertEqual(frame.log["gpf/time"][0], ref["time"][j])
                if periodic_y:
                    self.assertNotIn("gpf/walls_y", frame.log)
                else:
                    np.testing.assert_array_equal(frame.log["gpf/walls_y"], [-W / 2, W / 2])
                    # Disks stay between the walls.
                    self.assertTrue(np.all(np.abs(pos[:, 1]) <= W / 2 - 0.5 + 1e-5))
        # The pure-Python reader sees the same file layout (header, index, name list).
        with open(gsd_file, "rb") as raw, gsd.pygsd.GSDFile(raw) as f:
            self.assertEqual(f.schema, "hoomd")
            self.assertEqual(f.schema_version, (1, 4))
            self.assertEqual(f.gsd_version, (2, 0))
            self.assertTrue(f.application.startswith("gpf "))
            self.assertEqual(f.nframes, end - first)
            for k in range(end - first):
                np.testing.assert_array_equal(
                    f.read_chunk(k, "particles/velocity")[:, :2],
                    ref["velocity"][first + k].astype(np.float32))

    def test_gsd_of_a_channel_with_walls(self):
        r = self.export("walls/run.h5", "--format", "gsd")
        out = self.path("walls", "run.gsd")
        self.assertIn("wrote " + "walls/run.gsd", r.stdout)
        self.check_gsd("walls", out)

    def test_gsd_of_a_periodic_box(self):
        self.export("periodic", "--format", "gsd", "--out", "periodic.gsd", "--quiet")
        self.check_gsd("periodic", self.path("periodic.gsd"))

    def test_gsd_frame_range(self):
        frames = len(stored(self.path("walls", "run.h5"))["step"])
        self.export("walls/run.h5", "--out", "part.gsd", "--frames", "2:5")
        self.check_gsd("walls", self.path("part.gsd"), 2, 5)
        self.export("walls/run.h5", "--out", "last.gsd", "--frames", "-1")
        self.check_gsd("walls", self.path("last.gsd"), frames - 1, frames)

    # -- extended XYZ ---------------------------------------------------------------------------

    def check_xyz(self, run, xyz_file, first=0, end=None):
        ref = stored(self.path(run, "run.h5"))
        L, W = ref["edges"]
        periodic_y = ref["boundary"][1] == "periodic"
        end = len(ref["step"]) if end is None else end
        frames = ase.io.read(xyz_file, index=":", format="extxyz")
        self.assertEqual(len(frames), end - first)
        for k, atoms in enumerate(frames):
            j = first + k
            np.testing.assert_array_equal(atoms.cell[:], [[L, 0, 0], [0, W, 0], [0, 0, 1]])
            self.assertEqual(list(atoms.pbc), [True, periodic_y, False])
            self.assertEqual(set(atoms.get_chemical_symbols()), {"X"})
            # Exact: the numbers are written in their shortest round-trip form.
            np.testing.assert_array_equal(atoms.positions[:, :2], ref["position"][j])
            np.testing.assert_array_equal(atoms.positions[:, 2], 0)
            np.testing.assert_array_equal(atoms.arrays["velo"][:, :2], ref["velocity"][j])
            # ASE's own velocities (momenta / masses, m = 1), exactly.
            np.testing.assert_array_equal(atoms.get_velocities()[:, :2], ref["velocity"][j])
            np.testing.assert_array_equal(atoms.get_velocities()[:, 2], 0)
            np.testing.assert_array_equal(atoms.get_masses(), 1)
            np.testing.assert_array_equal(atoms.arrays["radius"], 0.5)
            np.testing.assert_array_equal(atoms.arrays["image"][:, :2], ref["image"][j])
            np.testing.assert_array_equal(atoms.arrays["image"][:, 2], 0)
            self.assertEqual(atoms.info["time"], ref["time"][j])
            self.assertEqual(atoms.info["step"], ref["step"][j])

    def test_xyz_of_a_channel_with_walls(self):
        self.export("walls", "--format", "xyz")
        self.check_xyz("walls", self.path("walls", "run.xyz"))

    def test_xyz_of_a_periodic_box_by_extension(self):
        self.export("periodic/run.h5", "--out", "periodic.xyz")
        self.check_xyz("periodic", self.path("periodic.xyz"))
        self.export("periodic/run.h5", "--out", "tail.xyz", "--frames", "3:")
        self.check_xyz("periodic", self.path("tail.xyz"), 3)

    # -- the motion -----------------------------------------------------------------------------

    def test_unwrapped_positions_carry_the_motion(self):
        coarse = stored(self.path("fast", "run.h5"))
        fine = stored(self.path("fast-fine", "run.h5"))
        L, W = coarse["edges"]
        # Recording never changes the physics: each far-apart frame is the close frame of its
        # time, bit for bit.
        at = np.searchsorted(fine["time"], coarse["time"])
        np.testing.assert_array_equal(fine["time"][at], coarse["time"])
        np.testing.assert_array_equal(fine["position"][at], coarse["position"])
        np.testing.assert_array_equal(fine["image"][at], coarse["image"])
        ref, largest = unwrapped_by_increments(fine["position"], L, W, False)
        self.assertLess(largest, L / 4)  # the close frames are close enough to unwrap
        ref = ref[at]
        # Disks cross the box several times between two far-apart frames: their positions
        # alone cannot say where they went.
        self.assertGreaterEqual(np.abs(np.diff(coarse["image"][..., 0], axis=0)).max(), 3)
        wrong, _ = unwrapped_by_increments(coarse["position"], L, W, False)
        self.assertGreater(np.max(np.abs(msd(wrong) / msd(ref) - 1)), 0.5)
        np.testing.assert_array_equal(coarse["image"][..., 1], 0)  # walls: no y images

        h5 = unwrapped(coarse)
        np.testing.assert_allclose(h5, ref, rtol=0, atol=1e-8)

        self.export("fast", "--format", "gsd", "--quiet")
        with gsd.hoomd.open(self.path("fast", "run.gsd"), "rb") as traj:
            via_gsd = np.array([f.particles.position[:, :2].astype(np.float64) +
                                f.particles.image[:, :2] * [L, W] + f.log["gpf/lab_offset"]
                                for f in traj])
        self.export("fast", "--format", "xyz", "--quiet")
        via_xyz = np.array([a.positions[:, :2] + a.arrays["image"][:, :2] *
                            [a.cell[0, 0], a.cell[1, 1]]
                            for a in ase.io.read(self.path("fast", "run.xyz"), index=":")])
        np.testing.assert_array_equal(via_xyz, h5)
        np.testing.assert_allclose(via_gsd, ref, rtol=0, atol=4e-7 * L)  # float32 positions
        want = msd(ref)
        for name, r, rtol in (("run.h5", h5, 1e-12), ("GSD", via_gsd, 1e-6),
                              ("XYZ", via_xyz, 1e-12)):
            np.testing.assert_allclose(msd(r), want, rtol=rtol, err_msg=name)

    def test_images_of_a_periodic_box_unwrap_both_directions(self):
        ref = stored(self.path("periodic", "run.h5"))
        L, W = ref["edges"]
        by_steps, largest = unwrapped_by_increments(ref["position"], L, W, True)
        self.assertLess(largest, min(L, W) / 4)
        np.testing.assert_allclose(unwrapped(ref), by_steps, rtol=0, atol=1e-9)
        self.assertGreater(np.abs(ref["image"]).sum(), 0)  # some disk did cross an edge

    # -- the neighbour recipes of docs/export.md ---------------------------------------------------
    # freud is no Debian package, so the recipes' geometry is checked with scipy instead, whose
    # periodic k-d tree and Voronoi diagram of explicit images stand in for freud's periodic box.

    def walls_frame(self):
        self.export("walls", "--format", "gsd", "--out", "recipe.gsd", "--frames", "-1",
                    "--quiet", "--force")
        with gsd.hoomd.open(self.path("recipe.gsd"), "rb") as traj:
            frame = traj[0]
            L, W = (float(v) for v in frame.configuration.box[:2])
            return frame.particles.position[:, :2].astype(np.float64), L, W

    def test_neighbours_in_a_box_padded_by_r_max_never_cross_the_walls(self):
        from scipy.spatial import cKDTree
        pos, L, W = self.walls_frame()
        r_max = 2.5
        # What the walls allow: pairs within r_max, x by the minimum image, y straight.
        d = pos[:, None, :] - pos[None, :, :]
        d[..., 0] -= L * np.round(d[..., 0] / L)
        i, j = np.nonzero(np.triu(np.hypot(d[..., 0], d[..., 1]) < r_max, 1))
        want = set(zip(i.tolist(), j.tolist()))

        def pairs(height):  # every direction periodic, as in freud's box
            shifted = pos + [L / 2, height / 2]
            return cKDTree(shifted, boxsize=[L, height]).query_pairs(r_max)

        self.assertEqual(pairs(W + 2 * r_max), want)
        # The box as GSD gives it makes wall disks neighbours across the channel.
        self.assertGreater(len(pairs(W) - want), 0)

    def test_voronoi_with_mirror_images_keeps_every_cell_between_the_walls(self):
        from scipy.spatial import Voronoi
        pos, L, W = self.walls_frame()
        n = len(pos)
        lab_y = pos[:, 1] + W / 2
        # The recipe: the disks at y - W and their mirror images at W - y in a periodic box
        # 2 W high, here tiled explicitly (3 x 3 copies) for scipy.
        doubled = np.concatenate([np.c_[pos[:, 0], lab_y - W], np.c_[pos[:, 0], W - lab_y]])
        tiles = [doubled + [a * L, b * 2 * W] for a in (0, -1, 1) for b in (0, -1, 1)]
        vor = Voronoi(np.concatenate(tiles))
        area = 0.0
        for k in range(n):
            region = vor.regions[vor.point_region[k]]
            self.assertNotIn(-1, region)
            v = vor.vertices[region]
            # Every corner between the walls (y - W in [-W, 0]), none beyond.
            self.assertTrue(np.all(v[:, 1] >= -W - 1e-9) and np.all(v[:, 1] <= 1e-9), k)
            x, y = v[:, 0], v[:, 1]
            order = np.argsort(np.arctan2(y - y.mean(), x - x.mean()))
            x, y = x[order], y[order]
            area += 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))
        # The cells of the disks tile the channel exactly.
        self.assertAlmostEqual(area, L * W, delta=1e-9 * L * W)
        # Without the mirror images (the box as GSD gives it, periodic in y) cells of wall disks
        # reach across the walls.
        naive = Voronoi(np.concatenate([pos + [a * L, b * W] for a in (0, -1, 1)
                                        for b in (0, -1, 1)]))
        corners = np.concatenate([naive.vertices[naive.regions[naive.point_region[k]]]
                                  for k in range(n)])
        self.assertGreater(np.abs(corners[:, 1]).max(), W / 2 + 0.1)

    # -- gpf plot's data files --------------------------------------------------------------------

    def test_plot_data_reads_with_numpy(self):
        for what, panels in (("profiles", 3), ("gx", 1)):
            out = self.path("fast", what + ".svg")
            r = gpf("plot", "fast", "--what", what, "--out", out, cwd=self.dir)
            self.assertEqual(r.returncode, 0, r.stderr)
            csv = self.path("fast", what + ".csv")
            with open(csv, encoding="utf-8") as f:
                head = [next(f) for _ in range(4)]
            # Three comment lines, whatever the number of panels, then the header.
            self.assertEqual([line[0] for line in head], ["#", "#", "#", "p"], head)
            self.assertEqual(head[2].count(" panel "), panels, head[2])
            data = np.genfromtxt(csv, delimiter=",", skip_header=3, names=True, dtype=None,
                                 encoding="utf-8")
            self.assertEqual(data.dtype.names, ("panel", "series", "x", "y", "y_err"))
            self.assertEqual(sorted(set(data["panel"])), list(range(1, panels + 1)))
            self.assertTrue(np.all(np.isfinite(data["x"])))

    # -- errors ---------------------------------------------------------------------------------

    def refused(self, status, words, *args, absent=()):
        before = sorted(os.listdir(self.dir))
        r = gpf("export", *args, cwd=self.dir)
        self.assertEqual(r.returncode, status, r.stderr)
        self.assertEqual(r.stderr.count("\n"), 1, r.stderr)
        self.assertTrue(r.stderr.startswith("gpf: error: "), r.stderr)
        self.assertIn(words, r.stderr)
        self.assertEqual(sorted(os.listdir(self.dir)), before)
        for a in absent:
            self.assertFalse(os.path.exists(self.path(a)), a)

    def test_errors_are_one_line_and_write_nothing(self):
        self.refused(2, "--frames 5:3 selects no frame", "walls", "--format", "gsd",
                     "--frames", "5:3", absent=["walls/run.gsd"])
        self.refused(2, "--frames 0:999 selects no frame", "walls", "--out", "x.xyz",
                     "--frames", "0:999")
        self.refused(2, "--frames a:b is not a range", "walls", "--out", "x.xyz", "--frames",
                     "a:b")
        self.refused(2, "--format pdb is not a format; allowed: gsd, xyz", "walls", "--format",
                     "pdb")
        self.refused(2, "needs --format gsd or --format xyz", "walls")
        self.refused(2, "cannot tell the format", "walls", "--out", "x.dat")
        self.refused(1, "no trajectory to export", "plain", "--format", "gsd",
                     absent=["plain/run.gsd"])
        self.refused(1, "nowhere/run.h5: no such file", "nowhere/run.h5", "--format", "xyz")
        self.refused(1, "cannot write", "walls", "--out", "missing-dir/x.gsd")
        r = gpf("exprot", "walls")
        self.assertEqual(r.returncode, 2)
        self.assertIn("unknown command 'exprot'; did you mean 'export'?", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
