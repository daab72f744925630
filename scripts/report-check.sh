#!/bin/sh
# make report-check: renders the report in headless Chromium (Debian's `chromium` package,
# `apt-get install chromium`; not part of CI) and fails on a console error, a missing figure
# or an empty one (the page's own check, `SELF_CHECK` in src/plot/report.rs, reports them as
# console errors and in <body data-check>); saves a screenshot of the whole page.
#
#   sh scripts/report-check.sh runs/report.html runs/report.png
set -eu
html=${1:?usage: report-check.sh REPORT.html SCREENSHOT.png}
png=${2:?usage: report-check.sh REPORT.html SCREENSHOT.png}
browser=${CHROMIUM:-}
if [ -z "$browser" ]; then
  for b in chromium chromium-browser google-chrome; do
    if command -v "$b" >/dev/null 2>&1; then browser=$b; break; fi
  done
fi
if [ -z "$browser" ]; then
  echo "report-check: no Chromium found: apt-get install chromium (or set CHROMIUM=/path/to/chrome)" >&2
  exit 2
fi
[ -f "$html" ] || { echo "report-check: $html: no such file (make report writes it)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT INT TERM
url="file://$(cd "$(dirname "$html")" && pwd)/$(basename "$html")"
run() {
  # A fresh profile each time; no network, no first-run dialogs, console messages on stderr.
  profile=$1; shift
  "$browser" --headless --no-sandbox --disable-gpu --disable-background-networking \
    --no-first-run --no-default-browser-check --hide-scrollbars \
    --user-data-dir="$work/profile-$profile" --enable-logging=stderr --v=0 \
    --virtual-time-budget=10000 "$@"
}
width=1280
run 1 --window-size=$width,1000 --dump-dom "$url" >"$work/dom.html" 2>"$work/log1.txt" || {
  echo "report-check: $browser failed on $html:" >&2; tail -20 "$work/log1.txt" >&2; exit 2; }
check=$(sed -n 's/.*<body[^>]* data-check="\([^"]*\)".*/\1/p' "$work/dom.html" | head -1)
height=$(sed -n 's/.*<body[^>]* data-height="\([0-9]*\)".*/\1/p' "$work/dom.html" | head -1)
# The console's messages: Chromium logs them as `CONSOLE(line)] "text", source: …`.
errors=$(grep -E 'CONSOLE|Uncaught' "$work/log1.txt" || true)
[ -n "$height" ] || height=4000
# A screenshot of the whole page (capped: Chromium's largest surface).
[ "$height" -le 16000 ] || height=16000
run 2 --window-size=$width,$height --screenshot="$work/shot.png" "$url" >/dev/null 2>"$work/log2.txt" || {
  echo "report-check: the screenshot failed:" >&2; tail -20 "$work/log2.txt" >&2; exit 2; }
mv "$work/shot.png" "$png"
figures=$(grep -o '<figure' "$work/dom.html" | wc -l)
echo "report-check: $html rendered at ${width} px (page height $height px, $figures figures): ${check:-no result from the page's check}; screenshot $png"
status=0
if [ -n "$errors" ]; then
  echo "report-check: console errors:" >&2
  printf '%s\n' "$errors" | sed 's/^/  /' >&2
  status=1
fi
case "$check" in
  ok*) ;;
  *) echo "report-check: the page's check did not pass (${check:-it did not run})" >&2; status=1 ;;
esac
exit $status
