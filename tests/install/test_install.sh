#!/usr/bin/env bash
# cmake --install into a fresh prefix (no root): gpf, its shaders, scenes, the local Slurm
# cluster's script and the docs land there, and the installed gpf draws with the shaders
# installed beside it, not with the source tree's. Usage: test_install.sh BUILD_DIR
set -euo pipefail
build="$1"
prefix="$(mktemp -d "${TMPDIR:-/tmp}/gpf-test-install-XXXXXX")"
trap 'rm -rf "$prefix"' EXIT
fail() {
  echo "test_install: FAILED: $*" >&2
  exit 1
}

cmake --install "$build" --prefix "$prefix" >"$prefix/install.log" || {
  cat "$prefix/install.log" >&2
  fail "cmake --install"
}
for f in bin/gpf share/gpf/shaders/disk.frag share/gpf/shaders/disk.vert \
  share/gpf/scenes/quickstart.toml share/gpf/scenes/fig1-smooth.toml \
  share/gpf/scripts/local-slurm.sh share/gpf/scripts/local-slurm/slurm.conf \
  share/doc/gpf/README.md share/doc/gpf/docs/cluster.md share/doc/gpf/docs/scenes.md; do
  [ -e "$prefix/$f" ] || fail "$prefix/$f was not installed"
done
[ -x "$prefix/bin/gpf" ] && [ -x "$prefix/share/gpf/scripts/local-slurm.sh" ] || fail "not executable"

# A run of an installed scene with frames, from another folder and without GPF_SHADER_DIR.
unset GPF_SHADER_DIR CI
cd "$prefix"
scene=(run share/gpf/scenes/quickstart.toml --out "$prefix/run" --quiet --set run.warmup=20
  --set run.sample=20 --set system.particles=200 --set render.every=2 --set render.width=160
  --set render.height=90)
bin/gpf --version
bin/gpf "${scene[@]}" || fail "the installed gpf could not run and draw"
ls "$prefix/run/frames/"*.png >/dev/null || fail "no frames drawn"

# A bundled scene by its bare name, from a folder that has no such file: the installed one.
mkdir "$prefix/elsewhere"
(cd "$prefix/elsewhere" && "$prefix/bin/gpf" run quickstart.toml --out "$prefix/by-name" --quiet \
  --set run.warmup=20 --set run.sample=20 --set system.particles=200) ||
  fail "the installed gpf did not find its bundled scene quickstart.toml by name"
[ -e "$prefix/by-name/run.h5" ] || fail "no run.h5 from the scene found by name"
# A name found nowhere: one error that names the installed scenes' folder.
if (cd "$prefix/elsewhere" && "$prefix/bin/gpf" run nosuch.toml 2>"$prefix/nosuch.txt"); then
  fail "a scene found nowhere was run"
fi
grep -qF "$prefix/share/gpf/scenes" "$prefix/nosuch.txt" ||
  fail "the error does not name the installed scenes: $(cat "$prefix/nosuch.txt")"

# A broken installed shader must be the one that fails: the installed copy is what gpf reads.
echo "this is not GLSL" >"$prefix/share/gpf/shaders/disk.frag"
if bin/gpf "${scene[@]}" --force 2>"$prefix/broken.txt"; then
  fail "a broken installed shader went unnoticed"
fi
grep -qF "$prefix/share/gpf/shaders/disk.frag" "$prefix/broken.txt" ||
  fail "the error does not name the installed shader: $(cat "$prefix/broken.txt")"
echo "test_install: passed: $prefix/bin/gpf with its shaders, scenes, scripts and docs"
