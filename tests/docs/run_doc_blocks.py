#!/usr/bin/python3
"""Runs every code block of README.md and docs/*.md, as a reader would paste them.

Usage (ctest runs it once per page, as the tests `doc_blocks.README`, `doc_blocks.plots`, ...):
    /usr/bin/python3 tests/docs/run_doc_blocks.py --source . --gpf build/gpf [--doc PAGE]
        [--list] [-k TEXT]

Every fenced block must say its language. Blocks in `sh`/`bash` run in bash, blocks in `python`
in /usr/bin/python3; `text` and `toml` blocks are output, layouts or scene snippets and are only
counted. Any other language must carry an opt-out annotation.

The blocks of a page run in order in one scratch folder of the page's own (all pages: README.md
first, then docs/ alphabetically; --doc PAGE: that page alone), which looks like the source tree
to them:
  - build/gpf is the gpf under test, scripts/ the source tree's;
  - scenes/ holds *fast* copies of the bundled scenes: the same files with at most 30 collisions
    per particle of warm-up and 3000 of sampling, frames of 320x180, and sweeps cut to their
    first two values of each key, so that a documented command runs in seconds and still does
    what it says (a trajectory, a movie, a density-wave analysis, a sweep that `gpf figures`
    can draw);
  - every path under /tmp/ is moved under the scratch folder's tmp/, so that concurrent test
    runs never share a file.

Annotations are HTML comments on the line(s) right before a block (invisible on a rendered page,
visible in the source) and are all counted and listed in the report:
  <!-- doc-test: skip: REASON -->          not run (too long, or needs software Debian lacks)
  <!-- doc-test: shape -->                 a build-and-run one-liner (README's first two, which
                                           get it without the annotation): each
                                           `&&` part is checked to name an existing script or a
                                           program on PATH; its build/gpf parts are run
  <!-- doc-test: replace "A" "B" -->       runs the block with text A replaced by B (e.g. a
                                           shorter measurement); A must occur
  <!-- doc-test: allow-fail: PREFIX -->    a command starting with PREFIX may exit non-zero
                                           (a documented kill)
  <!-- doc-test: before: COMMAND -->       runs the shell COMMAND first (what the block's own
                                           comment says it needs, e.g. the run it reads)
Pages are independent of each other, so that they can run in parallel: a block that reads a run
another page makes says what it needs with `before:`.
A block fails when any command in it exits non-zero (bash: checked after every command, not
only the last) or when it takes longer than its timeout.
"""
import argparse
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib

RUN_LANGUAGES = {"sh": "bash", "bash": "bash", "python": "python"}
DATA_LANGUAGES = {"text", "toml"}
FENCE = re.compile(r"^(\s*)```(\S*)\s*$")
ANNOTATION = re.compile(r"^\s*<!--\s*doc-test:\s*(.*?)\s*-->\s*$")
BLOCK_TIMEOUT = 240  # seconds; the slowest blocks take ~20 s on two busy cores

# ---- fast scenes ------------------------------------------------------------------------------

FAST_WARMUP = 30       # collisions per particle of warm-up
FAST_SAMPLE = 3000     # ... and of sampling: enough rows (64) for a density-wave analysis
FAST_FRAME = (320, 180)


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_key(k):
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else toml_value(k)


def dump_toml(d):
    out = [f"{toml_key(k)} = {toml_value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            out.append(f"\n[{toml_key(k)}]")
            out += [f"{toml_key(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(out) + "\n"


def fast_scene(text):
    d = tomllib.loads(text)
    run = d.setdefault("run", {})
    if run.get("warmup") == "auto":
        run["steady_window"] = min(run.get("steady_window", 2e4), FAST_WARMUP)
        run["warmup_max"] = min(run.get("warmup_max", 1e6), 2 * FAST_WARMUP)
    else:
        run["warmup"] = min(run.get("warmup", 1e5), FAST_WARMUP)
    run["sample"] = min(run.get("sample", 3e5), FAST_SAMPLE)
    render = d.setdefault("render", {})
    render["width"], render["height"] = FAST_FRAME
    if "sweep" in d:
        for k, v in d["sweep"].items():
            if isinstance(v, list):
                d["sweep"][k] = v[:2]
    return dump_toml(d)


# ---- reading the documents --------------------------------------------------------------------

class Block:
    def __init__(self, doc, line, lang, text, notes):
        self.doc, self.line, self.lang, self.text, self.notes = doc, line, lang, text, notes

    @property
    def where(self):
        return f"{self.doc}:{self.line}"

    def note(self, kind):
        return [n[len(kind):].strip() for n in self.notes if n.startswith(kind)]


def blocks_of(source, doc):
    lines = open(os.path.join(source, doc), encoding="utf-8").read().split("\n")
    blocks, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, lang, start = m.group(1), m.group(2), i
        notes, j = [], i - 1
        while j >= 0 and ANNOTATION.match(lines[j]):
            notes.insert(0, ANNOTATION.match(lines[j]).group(1))
            j -= 1
        body = []
        i += 1
        while i < len(lines) and not re.match(r"^\s*```\s*$", lines[i]):
            body.append(lines[i][len(indent):] if lines[i].startswith(indent) else lines[i])
            i += 1
        if i == len(lines):
            raise SystemExit(f"{doc}:{start + 1}: unclosed code block")
        # README's first two blocks are its install-build-run one-liners: checked for shape, so
        # that the file starts with the two commands and nothing else.
        if doc == "README.md" and len(blocks) < 2 and not notes:
            notes = ["shape"]
        blocks.append(Block(doc, start + 1, lang, "\n".join(body) + "\n", notes))
        i += 1
    return blocks


def documents(source):
    docs = ["README.md"] + sorted(os.path.relpath(p, source)
                                  for p in glob.glob(os.path.join(source, "docs", "*.md")))
    return [d for d in docs if os.path.exists(os.path.join(source, d))]


# ---- running ----------------------------------------------------------------------------------

def make_sandbox(source, gpf):
    box = tempfile.mkdtemp(prefix="gpf-doc-blocks-")
    os.makedirs(os.path.join(box, "build"))
    os.symlink(os.path.abspath(gpf), os.path.join(box, "build", "gpf"))
    os.symlink(os.path.join(os.path.abspath(source), "scripts"), os.path.join(box, "scripts"))
    os.makedirs(os.path.join(box, "scenes"))
    for p in glob.glob(os.path.join(source, "scenes", "*.toml")):
        with open(p) as f:
            text = f.read()
        with open(os.path.join(box, "scenes", os.path.basename(p)), "w") as f:
            f.write(fast_scene(text))
    os.makedirs(os.path.join(box, "tmp"))
    return box


def prepare(block, box):
    text = block.text
    for spec in block.note("replace"):
        parts = shlex.split(spec)
        if len(parts) != 2:
            raise ValueError(f"{block.where}: replace needs two quoted strings, got {spec!r}")
        if parts[0] not in text:
            raise ValueError(f"{block.where}: replace: {parts[0]!r} is not in the block")
        text = text.replace(parts[0], parts[1])
    return text.replace("/tmp/", os.path.join(box, "tmp") + "/")


def bash_script(text, allowed):
    # Every command's status counts, not only the last one's: an ERR trap records each failure
    # (with the command), and the script exits non-zero if there was any.
    allow = " ".join(shlex.quote(a) for a in allowed)
    return ("doc_failed=0\nset -o pipefail -o errtrace\n"
            f"doc_allowed=({allow})\n"
            "doc_check() { local s=$1 c=$2 a; for a in \"${doc_allowed[@]}\"; do "
            "[[ $c == \"$a\"* ]] && return 0; done; "
            "echo \"doc-test: exit status $s: $c\" >&2; doc_failed=1; }\n"
            "trap 'doc_check $? \"$BASH_COMMAND\"' ERR\n"
            + text + "\nexit $doc_failed\n")


def run(block, box, env):
    for before in block.note("before:"):
        pre = Block(block.doc, block.line, "sh", before + "\n", [])
        ok, seconds, out = run(pre, box, env)
        if not ok:
            return False, seconds, f"before: {before} failed:\n{out}"
    text = prepare(block, box)
    started = time.monotonic()
    if RUN_LANGUAGES[block.lang] == "bash":
        cmd = ["bash", "-c", bash_script(text, block.note("allow-fail:"))]
    else:
        cmd = ["/usr/bin/python3", "-c", text]
    try:
        r = subprocess.run(cmd, cwd=box, env=env, capture_output=True, text=True,
                           timeout=BLOCK_TIMEOUT)
        ok, out = r.returncode == 0, r.stdout + r.stderr
    except subprocess.TimeoutExpired as e:
        ok = False
        out = f"timed out after {BLOCK_TIMEOUT} s\n" + str(e.stdout or "") + str(e.stderr or "")
    return ok, time.monotonic() - started, out


def check_shape(block, box, env, source):
    """README's build-and-run one-liners: every `&&` part names a script of the source tree or a
    program on PATH; the build/gpf parts are run; the test suite's one-liner is .ci/run's."""
    problems = []
    for part in [p.strip() for p in block.text.strip().split("&&")]:
        words = shlex.split(part)
        prog = words[0]
        if prog == "build/gpf":
            ok, _, out = run(Block(block.doc, block.line, "sh", part + "\n", []), box, env)
            if not ok:
                problems.append(f"`{part}` failed:\n{out}")
        elif "/" in prog:
            path = os.path.join(source, prog)
            if not (os.path.isfile(path) and os.access(path, os.X_OK)):
                problems.append(f"`{prog}` is not an executable file of the source tree")
        elif shutil.which(prog) is None:
            problems.append(f"`{prog}` is not on PATH")
    if "ctest" in block.text:
        ci = open(os.path.join(source, ".ci", "run")).read()
        if block.text.strip() not in ci:
            problems.append("the test-suite one-liner is not the command .ci/run runs")
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--source", default=".")
    ap.add_argument("--gpf", default="build/gpf")
    ap.add_argument("--list", action="store_true", help="list the blocks and what would happen")
    ap.add_argument("--doc", help="only this page (README.md or docs/NAME.md)")
    ap.add_argument("-k", default="", help="only blocks whose file:line contains this")
    ap.add_argument("--keep", action="store_true", help="keep the scratch folder")
    args = ap.parse_args()

    docs = documents(args.source)
    if args.doc:
        if args.doc not in docs:
            raise SystemExit(f"--doc {args.doc}: not one of {', '.join(docs)}")
        docs = [args.doc]
    blocks = [b for d in docs for b in blocks_of(args.source, d)]
    counts = {"passed": 0, "failed": 0, "skipped": 0, "shape": 0, "data": 0}
    failures, skips, notes = [], [], []
    box = None if args.list else make_sandbox(args.source, args.gpf)
    env = dict(os.environ)
    env.pop("CI", None)  # as a reader's terminal: no CI-specific behaviour
    env["PATH"] = os.path.join(box or ".", "build") + os.pathsep + env.get("PATH", "")
    for b in blocks:
        if args.k and args.k not in b.where:
            continue
        skip = b.note("skip:")
        if b.lang == "":
            failures.append((b, "a code block without a language; say ```sh, ```python, "
                                "```text, ...", 0))
            counts["failed"] += 1
            continue
        if skip:
            counts["skipped"] += 1
            skips.append((b, skip[0]))
            continue
        if b.lang in DATA_LANGUAGES:
            counts["data"] += 1
            continue
        if b.lang not in RUN_LANGUAGES:
            failures.append((b, f"```{b.lang} is neither run nor data; annotate it "
                                "<!-- doc-test: skip: REASON -->", 0))
            counts["failed"] += 1
            continue
        for n in b.notes:
            if not n.startswith("skip:"):
                notes.append((b, n))
        if args.list:
            print(f"{b.where}: {b.lang}" + (" (shape)" if "shape" in b.notes else ""))
            continue
        if "shape" in b.notes:
            t0 = time.monotonic()
            problems = check_shape(b, box, env, args.source)
            counts["shape"] += 1
            if problems:
                counts["failed"] += 1
                failures.append((b, "\n".join(problems), time.monotonic() - t0))
            else:
                counts["passed"] += 1
                print(f"ok    {b.where} (shape) {time.monotonic() - t0:.1f} s", flush=True)
            continue
        ok, seconds, out = run(b, box, env)
        if ok:
            counts["passed"] += 1
            print(f"ok    {b.where} {b.lang} {seconds:.1f} s", flush=True)
        else:
            counts["failed"] += 1
            failures.append((b, out, seconds))
            print(f"FAIL  {b.where} {b.lang} {seconds:.1f} s", flush=True)

    for b, reason in skips:
        print(f"skip  {b.where} {b.lang}: {reason}")
    for b, n in notes:
        print(f"note  {b.where}: {n}")
    for b, out, seconds in failures:
        print(f"\n---- {b.where} ({b.lang}) failed:\n{b.text}---- output:\n{out.strip()}")
    if box and not args.keep:
        shutil.rmtree(box, ignore_errors=True)
    elif box:
        print(f"scratch folder kept: {box}")
    print(f"\ndoc blocks: {counts['shape']} shape-checked, {counts['skipped']} skipped by "
          f"annotation, {counts['data']} text/toml not run")
    print(f"{counts['passed']} passed, {counts['failed']} failed, {counts['skipped']} skipped")
    return 1 if counts["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
