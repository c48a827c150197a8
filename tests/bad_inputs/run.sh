#!/usr/bin/env bash
# Runs every case of cases.tsv through the teach binary (teach-train for lines starting so):
# each must exit with the expected code, print exactly one line on stderr, starting
# "teach: error: " (or "teach-train: error: ") and containing the
# expected text, and leave nothing at its output paths ($W/out*, temp files included).
# Usage: run.sh TEACH_BIN SHARED_DIR SOURCE_DIR [CASES.tsv]
set -uo pipefail
teach=$(cd "$(dirname "$1")" && pwd)/$(basename "$1") SHARED=$2 SRC=$3
table=${4:-$(dirname "$0")/cases.tsv}
export SHARED SRC
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
n=0 bad=0 skipped=0
declare -A seen=()
# The train cases need teach-train beside teach (the sanitizer build has no LibTorch).
have_train=0; [ -x "$(dirname "$teach")/teach-train" ] && have_train=1
while IFS=$'\t' read -r id code expect setup cmdline; do
  case "$id" in ''|'#'*) continue ;; esac
  n=$((n + 1))
  if [ -n "${seen[$id]:-}" ]; then echo "FAIL $id: duplicate case id"; bad=$((bad + 1)); continue; fi
  seen[$id]=1
  if [ $have_train = 0 ] && [[ "$cmdline" =~ ^([A-Z_]+=[^\ ]*\ )*(teach-)?train ]]; then skipped=$((skipped + 1)); continue; fi
  W="$root/$id"
  mkdir -p "$W"
  export W
  # setup: NAME=TEXT;;NAME=TEXT (printf %b escapes), or NAME=@COMMAND (its stdout), or -
  if [ "$setup" != "-" ]; then
    mapfile -t files < <(printf "%s" "$setup" | sed "s/;;/\n/g")
    for f in "${files[@]}"; do
      name=${f%%=*} content=${f#*=}
      mkdir -p "$(dirname "$W/$name")"
      if [ "${content:0:1}" = "@" ]; then
        (set +o pipefail; eval "${content:1}") >"$W/$name" || { echo "FAIL $id: setup of $name failed"; bad=$((bad + 1)); continue 2; }
      else
        printf '%b' "$content" >"$W/$name"
      fi
    done
  fi
  eval "args=($cmdline)"
  # Leading NAME=VALUE words are the command's environment (RANK=1 WORLD_SIZE=2 train ...).
  envs=()
  while [ ${#args[@]} -gt 0 ] && [[ "${args[0]}" =~ ^[A-Z_]+= ]]; do envs+=("${args[0]}"); args=("${args[@]:1}"); done
  # A command line starting "teach-train" runs teach-train (beside teach) instead.
  bin=$teach prefix="teach: error: "
  if [ "${args[0]:-}" = teach-train ]; then
    bin=$(dirname "$teach")/teach-train prefix="teach-train: error: " args=("${args[@]:1}")
  fi
  err=$(cd "$W" && env "${envs[@]}" "$bin" "${args[@]}" 2>&1 >/dev/null)
  rc=$?
  lines=$(printf '%s' "$err" | grep -c '')
  problem=""
  if [ "$rc" -ne "$code" ]; then problem="exit $rc, expected $code"
  elif [ "$lines" -ne 1 ]; then problem="$lines lines on stderr"
  elif [[ "$err" != "$prefix"* ]]; then problem="stderr does not start with '$prefix'"
  elif [[ "$err" != *"$expect"* ]]; then problem="stderr lacks '$expect'"
  elif compgen -G "$W/out*" >/dev/null || compgen -G "$W/.out*" >/dev/null; then
    problem="left output behind: $(cd "$W" && ls -d out* .out* 2>/dev/null | tr '\n' ' ')"
  fi
  if [ -n "$problem" ]; then
    echo "FAIL $id: $problem"
    echo "     teach $cmdline"
    printf '     stderr: %s\n' "$err"
    bad=$((bad + 1))
  else
    printf 'ok   %-34s %s  [exit %d]\n' "$id" "$err" "$rc"
  fi
done <"$table"
if [ "$bad" -ne 0 ]; then
  echo "bad inputs: $bad of $n cases failed"
  exit 1
fi
echo "bad inputs: $n cases, all ok${skipped:+$([ $skipped -gt 0 ] && echo " ($skipped train cases skipped: no teach-train beside teach)")}"
