#!/usr/bin/python3
"""H5MD 1.1 conformance of a real run.h5, read with h5py (not with gpf's own reader).

ctest runs it as the test `h5md_conformance`, with GPF_BINARY naming the gpf binary: it runs a
tiny scene with a trajectory and the density-wave field (so that every kind of element gpf
writes is present), then checks the requirements listed in REQUIREMENTS one by one and prints
each with its verdict. The references are to the H5MD 1.1.0 specification and its units module
1.0 (h5md.nongnu.org); "gpf:" marks gpf's own rules on top of H5MD.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

GPF = os.path.abspath(os.environ.get("GPF_BINARY", "build/gpf"))

SCENE = """name = "conformance"
[system]
particles = 80
width = 9
area_fraction = 0.3
[collisions]
e_n = 0.9
[run]
warmup = 20
sample = 40
[output]
trajectory_every = 0.25  # close frames: the image check unwraps them by the minimum image
[waves]
enabled = true
"""

REQUIREMENTS = [
    ("root", "H5MD root level: the group h5md, and no root groups but h5md, particles, "
             "observables, connectivity and parameters (General organization, H5MD root level)"),
    ("version", "h5md/version: Integer attribute of simple dataspace [2], = [1, 1] "
                "(H5MD metadata)"),
    ("author", "h5md/author/name: fixed-length string, scalar dataspace, a real name (not "
               "empty, not 'unknown'); email, if present, fixed-length scalar of the form "
               "email@domain.tld (H5MD metadata)"),
    ("creator", "h5md/creator/name and version: fixed-length strings, scalar dataspace, not "
                "empty; name = 'gpf' (H5MD metadata)"),
    ("modules", "h5md/modules/<module>/version: Integer[2] for every module (Modules)"),
    ("units-module", "h5md/modules/units: declared, version [1, 0], system a scalar "
                     "variable-length string (units module: Module name and version, Unit "
                     "system definition)"),
    ("h5md-clean", "gpf: /h5md carries only what H5MD defines (the attribute version; the "
                   "groups author, creator, modules); gpf's own marks live in /parameters"),
    ("box", "particles/<group>/box in every particles group: dimension an Integer scalar "
            "attribute, boundary a fixed-length string attribute [D] of 'periodic' or "
            "'none', edges a Float [D] dataset (Simulation box)"),
    ("particles", "particles/<group>/<element> (position, velocity, ...): time-dependent "
                  "elements with step Integer[variable], time Float[variable] and value "
                  "[variable][N][D], N and D the same for all, D = box dimension (Particles "
                  "group, Time-dependent data)"),
    ("image", "particles/<group>/image, where present (gpf: always with a trajectory): "
              "Integer value of position's shape, sampled with position (the same step and "
              "time), 0 along a non-periodic dimension (Particles group: image); gpf: unwraps "
              "the positions, position + image * edges"),
    ("time-dependent", "every time-dependent element (a group with step and value): step "
                       "Integer, 1-D; time, if present, Float or Integer of the same length; "
                       "value's first dimension that length; step and time monotonically "
                       "increasing (Time-dependent data, Explicit step and time storage)"),
    ("units-attributes", "every unit attribute: scalar dataspace, variable-length string, ASCII "
                         "(units module: Unit attribute)"),
    ("units-grammar", "every unit string: unit factors separated by a space, each a number "
                      "(at most one, first) or a symbol of the declared system with an "
                      "optional non-zero signed integer power, no symbol twice (units "
                      "module: Unit string)"),
    ("units-where", "unit attributes sit on time and value of time-dependent elements and on "
                    "time-independent datasets, never on step (units module: Unit attribute); "
                    "gpf: every value, time and time-independent dataset under /particles and "
                    "/observables has one"),
    ("complete", "gpf: /parameters carries complete = 1 (parameters: application-specific, "
                 "layout left to the program)"),
]

SYMBOL = re.compile(r"^([A-Za-z]+)([+-][0-9]+)?$")
NUMBER = re.compile(r"^[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?$|^10[+-][0-9]+$")


def unit_problems(unit, symbols):
    """What is wrong with a unit string in the units module's grammar; [] if nothing."""
    if unit == "" or unit != unit.strip() or "  " in unit:
        return [f"{unit!r}: empty or badly spaced"]
    problems, seen = [], set()
    for i, factor in enumerate(unit.split(" ")):
        if NUMBER.match(factor):
            if i != 0:
                problems.append(f"{unit!r}: the number {factor!r} is not the first factor")
            continue
        m = SYMBOL.match(factor)
        if not m:
            problems.append(f"{unit!r}: {factor!r} is neither a number nor a symbol with an "
                            "integer power")
            continue
        sym, power = m.group(1), m.group(2)
        if power is not None and int(power) == 0:
            problems.append(f"{unit!r}: power 0 in {factor!r}")
        if sym not in symbols:
            problems.append(f"{unit!r}: {sym!r} is not a symbol of the unit system")
        if sym in seen:
            problems.append(f"{unit!r}: {sym!r} twice")
        seen.add(sym)
    return problems


def string_kind(attr_id):
    """(is variable-length, cset, is scalar) of an h5py attribute id."""
    t = attr_id.get_type()
    if not isinstance(t, h5py.h5t.TypeStringID):
        return None
    return t.is_variable_str(), t.get_cset(), attr_id.shape == ()


class Checker:
    def __init__(self, path):
        self.f = h5py.File(path, "r")
        self.problems = {name: [] for name, _ in REQUIREMENTS}

    def fail(self, req, text):
        self.problems[req].append(text)

    def fixed_scalar_string(self, req, obj, name):
        if name not in obj.attrs:
            self.fail(req, f"{obj.name} has no attribute {name}")
            return ""
        kind = string_kind(obj.attrs.get_id(name))
        if kind is None or kind[0] or not kind[2]:
            self.fail(req, f"{obj.name}/{name} is not a fixed-length scalar string")
        v = obj.attrs[name]
        return v.decode() if isinstance(v, bytes) else str(v)

    def int_pair(self, req, obj, name, want=None):
        if name not in obj.attrs:
            self.fail(req, f"{obj.name} has no attribute {name}")
            return
        v = obj.attrs[name]
        if not (isinstance(v, np.ndarray) and v.dtype.kind in "iu" and v.shape == (2,)):
            self.fail(req, f"{obj.name}/{name} is not an Integer[2]: {v!r}")
        elif want is not None and list(v) != want:
            self.fail(req, f"{obj.name}/{name} = {list(v)}, not {want}")

    def run(self):
        f = self.f
        # root
        if "h5md" not in f:
            self.fail("root", "no /h5md")
            return
        extra = set(f.keys()) - {"h5md", "particles", "observables", "connectivity", "parameters"}
        if extra:
            self.fail("root", f"root groups not in H5MD: {sorted(extra)}")
        h5md = f["h5md"]
        self.int_pair("version", h5md, "version", [1, 1])
        # author, creator
        name = self.fixed_scalar_string("author", h5md["author"], "name")
        if not name.strip() or name.strip().lower() == "unknown":
            self.fail("author", f"author name {name!r} is not a name")
        if "email" in h5md["author"].attrs:
            email = self.fixed_scalar_string("author", h5md["author"], "email")
            if not re.match(r"^[^@\s]+@[^@\s]+\.[^@\s]+$", email):
                self.fail("author", f"email {email!r} is not of the form email@domain.tld")
        creator = self.fixed_scalar_string("creator", h5md["creator"], "name")
        version = self.fixed_scalar_string("creator", h5md["creator"], "version")
        if creator != "gpf" or not version.strip():
            self.fail("creator", f"creator {creator!r} version {version!r}")
        # modules
        modules = h5md.get("modules")
        symbols = set()
        if modules is None:
            self.fail("units-module", "no /h5md/modules")
        else:
            for m in modules.values():
                self.int_pair("modules", m, "version")
            if "units" not in modules:
                self.fail("units-module", "no /h5md/modules/units")
            else:
                u = modules["units"]
                self.int_pair("units-module", u, "version", [1, 0])
                kind = string_kind(u.attrs.get_id("system")) if "system" in u.attrs else None
                if kind is None or not kind[0] or not kind[2]:
                    self.fail("units-module", "system is not a scalar variable-length string")
                system = u.attrs.get("system")
                system = system.decode() if isinstance(system, bytes) else system
                if system == "gpf":
                    symbols = {"d", "m", "tau"}
                    for s in sorted(symbols):
                        if s not in u.attrs:
                            self.fail("units-module", f"the gpf system does not define {s}")
                else:
                    self.fail("units-module", f"system {system!r}, expected 'gpf'")
        if set(h5md.attrs.keys()) - {"version"}:
            self.fail("h5md-clean", f"/h5md attributes {sorted(h5md.attrs.keys())}")
        if set(h5md.keys()) - {"author", "creator", "modules"}:
            self.fail("h5md-clean", f"/h5md groups {sorted(h5md.keys())}")
        # particles
        D = None
        for gname, g in f.get("particles", {}).items():
            if "box" not in g:
                self.fail("box", f"/particles/{gname} has no box")
                continue
            box = g["box"]
            dim = box.attrs.get("dimension")
            if dim is None or np.shape(dim) != () or np.asarray(dim).dtype.kind not in "iu":
                self.fail("box", f"{box.name}/dimension is not an Integer scalar")
                continue
            D = int(dim)
            kind = string_kind(box.attrs.get_id("boundary")) if "boundary" in box.attrs else None
            if kind is None or kind[0]:
                self.fail("box", f"{box.name}/boundary is not a fixed-length string")
            boundary = [b.decode() if isinstance(b, bytes) else b for b in box.attrs["boundary"]]
            if len(boundary) != D or set(boundary) - {"periodic", "none"}:
                self.fail("box", f"{box.name}/boundary = {boundary}")
            edges = box.get("edges")
            if not isinstance(edges, h5py.Dataset) or edges.shape != (D,) or \
                    edges.dtype.kind != "f":
                self.fail("box", f"{box.name}/edges is not a Float [{D}] dataset")
            shapes = set()
            for ename, e in g.items():
                if ename == "box":
                    continue
                if not isinstance(e, h5py.Group) or "value" not in e or "step" not in e:
                    self.fail("particles", f"{e.name} is not a time-dependent element")
                    continue
                v = e["value"]
                if v.ndim != 3 or v.shape[2] != D:
                    self.fail("particles", f"{v.name} has shape {v.shape}, not [var][N][{D}]")
                shapes.add(v.shape[1:])
                if v.maxshape[0] is not None:
                    self.fail("particles", f"{v.name}: first dimension is not variable")
            if len(shapes) > 1:
                self.fail("particles", f"particle elements of different N or D: {shapes}")
            self.check_image(g, boundary, edges)
        # every time-dependent element, every unit attribute
        units_seen = 0

        def visit(name, obj):
            nonlocal units_seen
            full = "/" + name
            if isinstance(obj, h5py.Group) and "value" in obj and "step" in obj and \
                    isinstance(obj["step"], h5py.Dataset):
                step, value = obj["step"], obj["value"]
                if step.ndim != 1 or step.dtype.kind not in "iu":
                    self.fail("time-dependent", f"{full}/step is not Integer[variable]")
                n = step.shape[0] if step.ndim == 1 else -1
                if value.shape[:1] != (n,):
                    self.fail("time-dependent", f"{full}/value has {value.shape[0]} rows, "
                                                f"step {n}")
                s = step[()]
                if n > 1 and not np.all(np.diff(s) > 0):
                    self.fail("time-dependent", f"{full}/step does not increase")
                if "time" in obj:
                    t = obj["time"]
                    if t.shape != (n,) or t.dtype.kind not in "fiu":
                        self.fail("time-dependent", f"{full}/time is not [{n}] Float/Integer")
                    elif n > 1 and not np.all(np.diff(t[()]) > 0):
                        self.fail("time-dependent", f"{full}/time does not increase")
                if "unit" in step.attrs:
                    self.fail("units-where", f"{full}/step has a unit")
            for a in obj.attrs:
                if a != "unit":
                    continue
                units_seen += 1
                kind = string_kind(obj.attrs.get_id(a))
                if kind is None or not kind[0] or kind[1] != h5py.h5t.CSET_ASCII or not kind[2]:
                    self.fail("units-attributes", f"{full}/unit is not a scalar variable-length "
                                                  "ASCII string")
                u = obj.attrs[a]
                u = u.decode() if isinstance(u, bytes) else u
                for p in unit_problems(u, symbols):
                    self.fail("units-grammar", f"{full}: {p}")
            # gpf: every dimensioned dataset carries a unit (step excepted).
            if isinstance(obj, h5py.Dataset) and (name.startswith("observables/") or
                                                  name.startswith("particles/")) \
                    and not name.endswith("/step") and "unit" not in obj.attrs:
                self.fail("units-where", f"{full} has no unit")

        f.visititems(visit)
        if units_seen < 50:
            self.fail("units-attributes", f"only {units_seen} unit attributes: not a real run?")
        params = f.get("parameters")
        if params is None or params.attrs.get("complete") != 1:
            self.fail("complete", "/parameters has no complete = 1")

    def check_image(self, g, boundary, edges):
        if "position" not in g:
            return
        if "image" not in g:
            self.fail("image", f"{g.name} has a position but no image")
            return
        image, position = g["image"], g["position"]
        v = image.get("value")
        if not isinstance(v, h5py.Dataset) or v.dtype.kind not in "iu" or \
                v.shape != position["value"].shape:
            self.fail("image", f"{image.name}/value is not Integer of position's shape")
            return
        for part in ("step", "time"):
            if part not in image or image[part].id != position[part].id and \
                    not np.array_equal(image[part][()], position[part][()]):
                self.fail("image", f"{image.name}/{part} is not position's")
        counts = v[()]
        for d, b in enumerate(boundary):
            if b == "none" and np.any(counts[..., d] != 0):
                self.fail("image", f"{image.name}: images along non-periodic dimension {d}")
        # Between two frames where a disk moved less than a quarter of the box (most of them
        # here), the minimum image tells its displacement; the unwrapped positions, position +
        # image * edges, must move by exactly that, crossings of the edges included.
        pos = position["value"][()]
        L = edges[()]
        unwrapped = pos + counts * L
        for k, b in enumerate(boundary):
            if b != "periodic":
                continue
            d = np.diff(pos[..., k], axis=0)
            d -= L[k] * np.round(d / L[k])
            close = np.abs(d) < L[k] / 4
            crossed = close & (np.diff(counts[..., k], axis=0) != 0)
            if close.mean() < 0.9 or not crossed.any():
                self.fail("image", f"{image.name}: too few close frames or no crossing to check "
                                   f"along dimension {k}")
            elif not np.allclose(np.diff(unwrapped[..., k], axis=0)[close], d[close], rtol=0,
                                 atol=1e-9):
                self.fail("image", f"{image.name} does not unwrap {position.name} along "
                                   f"dimension {k}")

    def report(self):
        failed = 0
        for name, text in REQUIREMENTS:
            problems = self.problems[name]
            failed += bool(problems)
            print(f"{'FAIL' if problems else 'ok  '}  [{name}] {text}")
            for p in problems[:10]:
                print(f"        {p}")
            if len(problems) > 10:
                print(f"        ... and {len(problems) - 10} more")
        print(f"{len(REQUIREMENTS) - failed} passed, {failed} failed")
        return failed


def main():
    # The grammar check itself, on strings it must accept and refuse.
    syms = {"d", "m", "tau"}
    for good in ["1", "d", "d tau-1", "m d+2 tau-2", "d-1 tau", "m tau-2", "60 tau", "10+3 d"]:
        assert unit_problems(good, syms) == [], good
    for bad in ["sqrt(g d)", "g d", "m g / d", "d^-1", "d tau-1 d", "d tau+0", "tau 2", "d  m"]:
        assert unit_problems(bad, syms), bad

    work = tempfile.mkdtemp(prefix="gpf-test-h5md-conformance-")
    try:
        with open(os.path.join(work, "scene.toml"), "w") as fh:
            fh.write(SCENE)
        env = dict(os.environ)
        env.pop("USER", None)  # the author must not fall back to "unknown"
        env.pop("LOGNAME", None)
        env.pop("GPF_AUTHOR", None)
        r = subprocess.run([GPF, "run", "scene.toml", "--out", "run", "--quiet"], cwd=work,
                           env=env, capture_output=True, text=True)
        if r.returncode != 0:
            print(r.stderr)
            print("0 passed, 1 failed")
            return 1
        path = os.path.join(work, "run", "run.h5")
        print(f"checking {path} against H5MD 1.1 and its units module 1.0:")
        c = Checker(path)
        c.run()
        return 1 if c.report() else 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
