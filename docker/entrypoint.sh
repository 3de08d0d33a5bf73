#!/bin/sh
# Runs the cogmap executable named by the first argument (cogmap, cogmap-vo, cogmap-grid, ...).
set -e
case "${1:-}" in
  cogmap | cogmap-*) ;;
  "") set -- cogmap --help ;;
  *) echo "cogmap image: the command must be a cogmap executable (got '$1'); available:" >&2
     ls /opt/cogmap/bin | grep -v entrypoint >&2
     exit 2 ;;
esac
exe="/opt/cogmap/bin/$1"
[ -x "$exe" ] || { echo "cogmap image: $1 is not in this image" >&2; exit 2; }
shift
exec "$exe" "$@"
