#!/usr/bin/env bash
# Installs Debian packages (no recommends) and shows apt's progress as a line every 10 % of the
# download and of the install, read from apt's machine-readable status (fd 3).
# Used by setup.sh and setup_npm.sh. Usage: scripts/apt_install.sh LABEL PACKAGE...
set -euo pipefail
label=$1
shift
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -q --no-install-recommends -o APT::Status-Fd=3 "$@" 3>&1 >/dev/null |
  awk -F: -v label="$label" '/^(dlstatus|pmstatus)/ { p = int($3 / 10) * 10; k = $1 p; if (!(k in seen)) { seen[k] = 1;
    printf "%s:   %s %d %%\n", label, ($1 == "dlstatus" ? "download" : "install"), p; fflush() } }'
