#!/usr/bin/env bash
# Checks that every C/C++ source of the project is formatted as .clang-format says (ctest
# format.check); prints the files that are not. Fix with: clang-format -i FILE...
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || { echo "check_format: clang-format is not installed (apt-get install clang-format)"; exit 1; }
mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.hpp' '*.c' | grep -v '^third_party/')
bad=()
for f in "${files[@]}"; do
  clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "check_format: ${#bad[@]} of ${#files[@]} files differ from .clang-format: ${bad[*]}"
  exit 1
fi
echo "check_format: ${#files[@]} files formatted"
