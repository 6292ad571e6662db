# Sourced by the by-hand scripts: sets `bin` to the toolframe binary — $TOOLFRAME, else the newer of
# build/release and build/ci — or exits 2 with a clear error. Run from the repository root.
bin=${TOOLFRAME:-}
if [[ -z "$bin" ]]; then  # the newer of the two builds
  for candidate in build/release/apps/toolframe/toolframe build/ci/apps/toolframe/toolframe; do
    if [[ -x "$candidate" && ( -z "$bin" || "$candidate" -nt "$bin" ) ]]; then bin=$candidate; fi
  done
fi
if [[ -z "$bin" || ! -x "$bin" ]]; then
  echo "error: no toolframe binary (build one: cmake --build --preset ci, or set TOOLFRAME)" >&2
  exit 2
fi
