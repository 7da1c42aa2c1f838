#!/usr/bin/env bash
# Runs a test's command once the tools it needs are found, looked up when the
# test runs (not when the build was configured): a tool installed after
# configuring is found, and a missing one fails the test naming what to install.
#   tests/need-tool.sh TOOL[,TOOL...] -- COMMAND ARGS...
# TOOL: node | chromium. The command sees PERNAV_NODE and PERNAV_CHROMIUM;
# a COMMAND of "node" runs the node found.
set -euo pipefail
[ $# -ge 3 ] && [ "$2" = "--" ] || { echo "usage: need-tool.sh TOOL[,TOOL...] -- COMMAND ARGS..." >&2; exit 2; }
tools=$1
shift 2

# TOOL -> the names it goes by on PATH, and the Debian package that has it.
lookup() {
  case "$1" in
    node) names="node nodejs"; package=nodejs ;;
    chromium) names="chromium chromium-browser"; package=chromium ;;
  esac
  for n in $names; do
    if path=$(command -v "$n"); then echo "$path"; return 0; fi
  done
  echo "MISSING TEST TOOL: $1 (looked for: $names on PATH=$PATH)." >&2
  echo "  Install it with \`bash scripts/install-deps.sh --tests\` (Debian package $package); no reconfigure needed." >&2
  return 1
}

for tool in ${tools//,/ }; do
  case "$tool" in node | chromium) ;; *) echo "need-tool.sh: unknown tool $tool" >&2; exit 2 ;; esac
done
missing=0
for tool in ${tools//,/ }; do
  if path=$(lookup "$tool"); then
    case "$tool" in
      node) export PERNAV_NODE=$path ;;
      chromium) export PERNAV_CHROMIUM=$path ;;
    esac
  else
    missing=1
  fi
done
[ "$missing" -eq 0 ] || exit 1
if [ "$1" = node ]; then
  shift
  exec "$PERNAV_NODE" "$@"
fi
exec "$@"
