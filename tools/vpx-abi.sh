#!/usr/bin/env bash
# Prints the ABI facts of every libvpx release in a libvpx git checkout, one
# line a release: `VERSION key=value ...` (tools/vpx-abi-probe.c). The table in
# src/encode/webm/vpx_abi.rs was written from this output; the test
# `vpx_abi_table_matches_the_installed_headers` checks the system's headers
# against it. Dev-only; needs git and a C compiler.
#   tools/vpx-abi.sh /path/to/libvpx [FIRST_TAG]
set -euo pipefail
repo=${1:?usage: tools/vpx-abi.sh LIBVPX_CHECKOUT [FIRST_TAG]}
first=${2:-v1.8.0}
probe="$(cd "$(dirname "$0")" && pwd)/vpx-abi-probe.c"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
git -C "$repo" tag --list 'v1.*' | grep -v -- -rc | sort -V | awk -v f="$first" '$0==f{p=1} p' |
while read -r tag; do
  rm -rf "$work/vpx" && mkdir -p "$work/vpx"
  for h in $(git -C "$repo" ls-tree --name-only "$tag" vpx/ | grep '\.h$'); do
    git -C "$repo" show "$tag:$h" > "$work/$h"
  done
  cc -O1 -I"$work" -o "$work/probe" "$probe"
  echo "${tag#v} $("$work/probe")"
done
