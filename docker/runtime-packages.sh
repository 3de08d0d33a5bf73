#!/bin/sh
# Prints the Debian packages that own the shared libraries the given executables load
# (ldd -> dpkg -S), one per line, sorted. Debian 12 has a merged /usr where dpkg may list a
# library under /lib while ldd reports /usr/lib (or the other way round): both are asked, in one
# dpkg call. Fails if a library has no owner.
set -eu
libs="$(for exe in "$@"; do ldd "$exe" | awk '/=> \// {print $3}'; done | sort -u)"
[ -n "$libs" ] || { echo "runtime-packages: no shared libraries found" >&2; exit 1; }
candidates="$(for lib in $libs; do
  for p in "$lib" "$(realpath "$lib")"; do echo "${p#/usr}"; echo "/usr${p#/usr}"; done
done | sort -u)"
# shellcheck disable=SC2086
owners="$(dpkg -S $candidates 2> /dev/null || true)"
missing=0
for lib in $libs; do
  real="$(realpath "$lib")"
  if ! printf '%s\n' "$owners" | sed 's/^.*: //' | grep -q -x -F \
    -e "${lib#/usr}" -e "/usr${lib#/usr}" -e "${real#/usr}" -e "/usr${real#/usr}"; then
    echo "runtime-packages: no package owns $lib" >&2
    missing=1
  fi
done
[ "$missing" = 0 ] || exit 1
printf '%s\n' "$owners" | cut -d: -f1 | tr ',' '\n' | sed 's/^ *//' | sort -u
