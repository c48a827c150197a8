#!/usr/bin/env bash
# clang-tidy (.clang-tidy's curated checks) over the C++ sources of the library, the CLI and the
# plugins, with build/'s compile commands. CI (.ci/run) runs it on the .cpp files the last commit
# touched (all of them where the checkout has no parent commit; 5.5 min on 2 cores);
# `scripts/tidy.sh --all` checks the whole tree (run it before merging to main).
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
elif base=$(git rev-parse -q --verify HEAD~1); then
  mapfile -t files < <(git diff --name-only --diff-filter=d "$base" -- 'src/teach/*.cpp' 'src/cli/*.cpp' 'src/plugins/*.cpp')
else  # a checkout without the parent commit: all of them
  mapfile -t files < <(git ls-files 'src/teach/*.cpp' 'src/cli/*.cpp' 'src/plugins/*.cpp')
fi
# Only what build/ compiles (the WebAssembly-only sources are not in its compile commands), and
# not kernels_isa.cpp: it is compiled once per ISA with that ISA's flags.
todo=()
for f in "${files[@]}"; do
  [[ "$f" == */kernels_isa.cpp ]] && continue
  grep -q "\"file\": \".*/$f\"" build/compile_commands.json && todo+=("$f")
done
echo "tidy: ${#todo[@]} files"
[ ${#todo[@]} -eq 0 ] && exit 0
printf '%s\n' "${todo[@]}" | xargs -P 2 -n 4 "$tidy" -p build --quiet 2> >(grep -v "warnings generated" >&2)
echo "tidy: clean"
