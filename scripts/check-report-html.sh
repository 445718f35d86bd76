#!/usr/bin/env bash
# Opens a photonav report.html in a real headless browser (Debian's chromium) and saves a
# screenshot beside it, so a person can check that the self-contained page renders.
#
#   scripts/check-report-html.sh runs/<time>-run/report.html
#
# Installs chromium with apt-get when it is missing (needs root, as on the dev machines).
set -euo pipefail
page="${1:?usage: $0 path/to/report.html}"
[ -f "$page" ] || { echo "no such file: $page" >&2; exit 2; }
if ! command -v chromium >/dev/null 2>&1; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium
fi
shot="$(dirname "$page")/report-screenshot.png"
profile="$(mktemp -d)"
trap 'rm -rf "$profile"' EXIT
# The flags keep chromium off the network (closed here) and out of the sandbox (root).
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync \
  --user-data-dir="$profile" --window-size=1100,2400 \
  --screenshot="$shot" "file://$(realpath "$page")" >/dev/null 2>&1
[ -s "$shot" ] || { echo "chromium wrote no screenshot" >&2; exit 1; }
echo "wrote $shot"
