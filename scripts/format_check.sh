#!/usr/bin/env bash
# Fails when a tracked C++ source is not clang-formatted (.clang-format: Google, 100 columns).
# Generated code lives in the build tree and is never tracked, so it is not checked.
# `scripts/format_check.sh --fix` formats the files instead.
set -euo pipefail
cd "$(dirname "$0")/.."
files=()
while IFS= read -r f; do
  [ -f "$f" ] && files+=("$f")  # a file deleted in the working tree is not checked
done < <(git ls-files '*.cpp' '*.h')
if [ "${1:-}" = --fix ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
if ! clang-format --dry-run -Werror "${files[@]}"; then
  echo "format-check: run scripts/format_check.sh --fix (or clang-format -i FILE)" >&2
  exit 1
fi
echo "format-check: ${#files[@]} files clean"
