#!/bin/sh
# Prints the Debian packages that own the shared libraries the given executables load
# (ldd -> dpkg -S), one per line, sorted. Handles Debian 12's merged /usr, where dpkg may list a
# library under /lib while ldd reports /usr/lib, or the other way round.
set -eu
owner() {
  for p in "$1" "$(realpath "$1")"; do
    for q in "$p" "${p#/usr}" "/usr$p"; do
      pkg="$(dpkg -S "$q" 2> /dev/null | head -n1 | cut -d: -f1)" || true
      if [ -n "$pkg" ]; then echo "$pkg"; return 0; fi
    done
  done
  echo "runtime-packages: no package owns $1" >&2
  return 1
}
for exe in "$@"; do
  ldd "$exe" | awk '/=> \// {print $3}'
done | sort -u | while read -r lib; do owner "$lib"; done | sort -u
