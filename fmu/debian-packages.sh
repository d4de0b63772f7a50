#!/usr/bin/env bash
# Makes sure Debian packages are installed: fmu/debian-packages.sh PACKAGE[>=VERSION]...
#
# What `make fmu-all` (the Windows cross build) and `make test-windows` (Wine) need beyond a
# machine with Rust and Python. As root, installs what is missing or too old (apt-get update
# first: rustc-web >= 1.89 is in bookworm-security, the main suite has 1.85); otherwise stops
# with the command to run.
set -euo pipefail

# unmet SPEC: true if the package is not installed, or older than the version asked for.
unmet() {
    local name=${1%%>=*} want=${1#*>=} have
    [ "$want" = "$1" ] && want=
    have=$(dpkg-query -W -f='${db:Status-Abbrev}|${Version}' "$name" 2>/dev/null || true)
    [[ $have == ii* ]] || return 0
    [ -n "$want" ] && ! dpkg --compare-versions "${have#*|}" ge "$want"
}

missing=()
for spec in "$@"; do
    if unmet "$spec"; then missing+=("${spec%%>=*}"); fi
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null; then
    echo "fmu/debian-packages.sh: missing or too old Debian packages: $*" >&2
    echo "  install as root: apt-get update && apt-get install ${missing[*]}" >&2
    exit 1
fi
echo "fmu/debian-packages.sh: installing ${missing[*]}"
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
# Again: a suite without the version asked for would leave it unmet.
for spec in "$@"; do
    if unmet "$spec"; then
        echo "fmu/debian-packages.sh: $spec is still unmet after apt-get install (is bookworm-security in the apt sources?)" >&2
        exit 1
    fi
done
