#!/usr/bin/python3
"""Prints the results of a gpf run.h5 as a markdown table (path, shape, unit, description).

docs/file-format.md's table of results is this script's output for a bundled scene:
    build/gpf run scenes/quickstart.toml && scripts/observables-table.py renders/quickstart/run.h5
Uses Debian's python3-h5py (/usr/bin/python3; a pyenv python may not see it).
"""
import sys

import h5py


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def main(path):
    rows = []

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and not name.endswith(("/step", "/time", "/value")):
            rows.append((name, obj.shape, text(obj.attrs.get("unit", "")),
                         text(obj.attrs.get("description", ""))))

    with h5py.File(path, "r") as f:
        f["observables"].visititems(visit)
        series = [k for k in f["observables"] if isinstance(f["observables"][k], h5py.Group)
                  and "value" in f["observables"][k]]
    names = {n for n, *_ in rows}
    print("| dataset under /observables | shape | unit | what |")
    print("|---|---|---|---|")
    for name, shape, unit, what in rows:
        if name.endswith(("_err", "_err_lower_bound", "_err_inefficiency")):
            continue
        err = " (error: `%s_err`)" % name if name + "_err" in names else ""
        if name + "_err_lower_bound" in names:
            err = (" (error: `%s_err`, 1 in `%s_err_lower_bound` where it is a lower bound, "
                   "statistical inefficiency `%s_err_inefficiency`)" % (name, name, name))
        shape_text = "x".join(str(s) for s in shape) if shape else "scalar"
        print(f"| `{name}` | {shape_text} | {unit} | {what.replace('|', '/')}{err} |")
    print()
    print("Time series (`/observables/<name>/{step,time,value}`): " +
          ", ".join(f"`{s}`" for s in sorted(series)) + ".")


if __name__ == "__main__":
    main(sys.argv[1])
