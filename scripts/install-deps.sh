#!/usr/bin/env bash
# Installs the Debian packages listed in scripts/debian-packages.txt that are missing. A line
# "PACKAGE [ARCH]" names a package for hosts of that Debian architecture only.
# Idempotent: when everything is present it prints one line and touches nothing. Runs
# `apt-get update` only when something has to be installed; uses sudo when not root.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
list="${1:-$here/debian-packages.txt}"

host_arch="$(dpkg --print-architecture)"
packages=()
while IFS= read -r line || [[ -n "$line" ]]; do
  line="${line%%#*}"                 # drop comments
  line="${line//[[:space:]]/}"       # and blanks
  if [[ "$line" =~ ^([^[]+)\[([a-z0-9]+)\]$ ]]; then  # PACKAGE [ARCH]
    [[ "${BASH_REMATCH[2]}" == "$host_arch" ]] || continue
    line="${BASH_REMATCH[1]}"
  fi
  [[ -n "$line" ]] && packages+=("$line")
done < "$list"

missing=()
for p in "${packages[@]}"; do
  status="$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)"
  [[ "$status" == "installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} Debian packages present"
  exit 0
fi

if [[ "$(id -u)" -eq 0 ]]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "install-deps: missing packages (${missing[*]}) and not root, and sudo is not installed" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive \
  apt-get install -y -q --no-install-recommends "${missing[@]}"
