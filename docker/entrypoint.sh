#!/bin/sh
# Runs the cogmap executable named by the first argument (cogmap, cogmap-vo, cogmap-grid, ...).
set -e
case "${1:-}" in
  cogmap | cogmap-*) ;;
  "") set -- cogmap --help ;;
  *) echo "cogmap image: the command must be a cogmap executable (got '$1'); available:" >&2
     for exe in /opt/cogmap/bin/cogmap*; do
       [ "$exe" = /opt/cogmap/bin/cogmap-entrypoint ] || echo "  ${exe##*/}" >&2
     done
     exit 2 ;;
esac
exe="/opt/cogmap/bin/$1"
[ -x "$exe" ] || { echo "cogmap image: $1 is not in this image" >&2; exit 2; }
shift
# Output and checkpoint folders on a fresh volume do not exist yet; the services expect them.
prev=""
for arg in "$@"; do
  case "$prev" in --state-dir | --out) mkdir -p "$arg" ;; esac
  prev="$arg"
done
exec "$exe" "$@"
