#!/usr/bin/env bash
# ctest viewer.lint: the HTML viewer's JavaScript, teach serve's web app (src/teach/serve/app/app.js) and
# teach.js's API (src/wasm/api.js), and the node scripts of the browser tests and bench/web_bench.mjs
# through the pinned ESLint (scripts/setup_npm.sh)
# with src/teach/io/viewer/.eslintrc.json: eslint:recommended, no var, const where possible,
# strict equality; no-inner-declarations is off (block-level functions are standard ES2015+ in
# strict code, and the viewer declares its functions inside its try block).
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)/src/teach/io/viewer
npm=${TEACH_NPM_DIR:-${TEACH_CACHE:-$HOME/.cache/teach}/npm}
eslint=$npm/node_modules/eslint/bin/eslint.js
[ -f "$eslint" ] || { echo "lint_viewer: $eslint is missing (run scripts/setup.sh)"; exit 1; }
node "$eslint" --no-eslintrc -c "$src/.eslintrc.json" --resolve-plugins-relative-to "$npm" --max-warnings 0 "$src/viewer.js" "$src/../../serve/app/app.js" \
  "$src/../../../wasm/api.js"
# The browser tests' and the web benchmark's node scripts (ES modules), with the same rules.
root=$src/../../../..
node "$eslint" --no-eslintrc -c "$src/.eslintrc.json" --env node --parser-options=sourceType:module \
  --parser-options=ecmaVersion:2022 --resolve-plugins-relative-to "$npm" --max-warnings 0 \
  "$root/tests/support/chromium.mjs" "$root/tests/serve/browser_test.mjs" "$root"/tests/web/*.mjs "$root/bench/web_bench.mjs"
echo "lint_viewer: viewer.js, app.js, src/wasm/api.js and the browser tests' scripts clean"
