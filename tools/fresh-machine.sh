#!/usr/bin/env bash
# Runs the README's two commands on a clean clone of HEAD, in a mount
# namespace where this machine looks like a fresh one with only Rust:
# pkg-config finds no vpx, /usr/include/vpx is absent and /usr/bin/chromium
# is absent (each hidden by an overlay whiteout; nothing is uninstalled).
# With --no-libvpx, libvpx's shared library is hidden too (then the WebM
# tests must say SKIPPED and the rest pass). Prints each command's wall time
# and the SKIPPED lines. Needs root (unshare -m) and overlayfs. --keep DIR
# keeps the clone and its build in DIR; run again with the same DIR, it
# reuses them (the times are then not a clean build's).
#   tools/fresh-machine.sh [--no-libvpx] [--keep DIR]
set -euo pipefail
hide_lib=0
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --no-libvpx) hide_lib=1 ;;
    --keep) keep=$2; shift ;;
    *) echo "usage: tools/fresh-machine.sh [--no-libvpx] [--keep DIR]" >&2; exit 2 ;;
  esac
  shift
done
repo=$(cd "$(dirname "$0")/.." && pwd)
work=${keep:-$(mktemp -d /tmp/mien-fresh.XXXXXX)}
mkdir -p "$work"
[ -n "$keep" ] || trap 'rm -rf "$work"' EXIT
[ -d "$work/clone" ] || git clone -q "$repo" "$work/clone"
export HIDE_LIB=$hide_lib WORK=$work
unshare -m --propagation private bash -euo pipefail -c '
  # An overlay over DIR whose upper layer holds a whiteout for each NAME.
  hide() {
    local dir=$1; shift
    local up=$(mktemp -d "$WORK/overlay.XXXXXX")
    mkdir -p "$up/upper" "$up/work"
    for name in "$@"; do mknod "$up/upper/$name" c 0 0; done
    mount -t overlay overlay -o "lowerdir=$dir,upperdir=$up/upper,workdir=$up/work" "$dir"
  }
  multiarch=$(gcc -print-multiarch)
  hide /usr/include vpx
  hide /usr/bin chromium
  if [ "$HIDE_LIB" = 1 ]; then
    libs=$(cd "/usr/lib/$multiarch" && ls libvpx.so* 2>/dev/null || true)
    [ -z "$libs" ] || hide "/usr/lib/$multiarch" $libs
  fi
  # After the library folder: an overlay over it would cover this one.
  hide "/usr/lib/$multiarch/pkgconfig" vpx.pc
  echo "in the namespace:"
  if pkg-config --exists vpx 2>/dev/null; then echo "  pkg-config finds vpx"; exit 1; else echo "  pkg-config finds no vpx"; fi
  [ ! -e /usr/include/vpx ] && echo "  /usr/include/vpx absent"
  [ ! -e /usr/bin/chromium ] && echo "  /usr/bin/chromium absent"
  if ls /usr/lib/$multiarch/libvpx.so* >/dev/null 2>&1; then echo "  libvpx library present: $(cd /usr/lib/$multiarch && ls libvpx.so.*)"; else echo "  no libvpx library"; fi
  cd "$WORK/clone"
  export CARGO_TARGET_DIR=$WORK/target CARGO_INCREMENTAL=0
  unset MIEN_REQUIRE CHROMIUM MIEN_LIBVPX
  t0=$(date +%s)
  cargo run --release -- sheet --face faces/sample.png --landmarks faces/sample.json -o out/sheet.png
  t1=$(date +%s)
  ls -l out/sheet.png
  cargo test 2>&1 | tee "$WORK/test.log" | grep -E "^SKIPPED|^test result|FAILED|panicked" || true
  status=${PIPESTATUS[0]}
  t2=$(date +%s)
  echo "first command: $((t1 - t0)) s; second: $((t2 - t1)) s, exit $status"
  echo "skipped:"; grep "^SKIPPED" "$WORK/test.log" || echo "  none"
  exit "$status"
'
