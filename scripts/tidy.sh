#!/usr/bin/env bash
# clang-tidy (.clang-tidy's curated checks) over the C++ sources of the library, the CLI and the
# plugins, with build/'s compile commands. CI (.ci/run) runs it on the files the last commit
# touched; `scripts/tidy.sh --all` checks the whole tree (run it before merging to main).
# Usage: scripts/tidy.sh [--all | FILE...]
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f build/compile_commands.json ] || { echo "tidy: no build/compile_commands.json (build first: scripts/test.sh)" >&2; exit 1; }
tidy=$(command -v clang-tidy-14 || command -v clang-tidy || true)
[ -n "$tidy" ] || { echo "tidy: clang-tidy not installed (scripts/setup.sh installs clang-tidy-14)" >&2; exit 1; }
if [ "${1:-}" = --all ]; then
  mapfile -t files < <(git ls-files 'src/teach/*.cpp' 'src/cli/*.cpp' 'src/plugins/*.cpp')
elif [ $# -gt 0 ]; then
  files=("$@")
else
  base=$(git rev-parse -q --verify HEAD~1 || true)
  mapfile -t files < <(git diff --name-only --diff-filter=d ${base:-HEAD} -- 'src/teach/*.cpp' 'src/cli/*.cpp' 'src/plugins/*.cpp')
fi
# Only what build/ compiles (the WebAssembly-only sources are not in its compile commands).
todo=()
for f in "${files[@]}"; do grep -q "\"file\": \".*/$f\"" build/compile_commands.json && todo+=("$f"); done
echo "tidy: ${#todo[@]} files"
[ ${#todo[@]} -eq 0 ] && exit 0
printf '%s\n' "${todo[@]}" | xargs -P 2 -n 4 "$tidy" -p build --quiet 2> >(grep -v "warnings generated" >&2)
echo "tidy: clean"
