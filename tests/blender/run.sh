#!/usr/bin/env bash
# ctest blender.addon: the add-on zip in headless Blender (test_addon.py, then test_addon_missing.py
# without the module), with this build's
# teach module (PYTHONPATH; --python-use-system-env lets Blender read it) and a throwaway
# Blender user folder, so that nothing of the machine's Blender setup is touched.
set -euo pipefail
zip=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export BLENDER_USER_CONFIG=$tmp/config BLENDER_USER_SCRIPTS=$tmp/scripts
rc=0
blender -b --factory-startup --python-use-system-env --python-exit-code 1 \
  --python "$(dirname "$0")/test_addon.py" -- "$zip" "$tmp" > "$tmp/log" 2>&1 || rc=$?
[ $rc = 0 ] && { blender -b --factory-startup --python-exit-code 1 --python "$(dirname "$0")/test_addon_missing.py" \
  -- "$zip" >> "$tmp/log" 2>&1 || rc=$?; }
grep -v -E '^(Read prefs|Blender quit|)$' "$tmp/log" || true
exit $rc
