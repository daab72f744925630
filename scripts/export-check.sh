#!/bin/sh
# make export-check: the generated controllers against the simulator. Exports both axes'
# iteration-1 laws as C (f64 and f32) and their first loops alone, simulates the test
# campaign (examples/campaigns/test-grid.json, 24 runs) and a step that clips both forces,
# with the second loops and with the first loop alone, compiles each law with
# `cc -std=c99 -Wall -Wextra -Werror -pedantic` and the replay driver
# tests/fixtures/export/replay.c, replays every run and fails unless every f64 force is the
# CSV's to 1e-9 N. Prints the largest f32 force error per axis. Fails when there is no C
# compiler (CC, default cc).
#
#   sh scripts/export-check.sh BIN PLANT CAMPAIGN OUT_DIR K_X K_Y [--compensation F]...
set -eu
bin=${1:?usage: export-check.sh BIN PLANT CAMPAIGN OUT_DIR K_X K_Y [--compensation F]...}
plant=$2; campaign=$3; out=$4; kx=$5; ky=$6
shift 6
cc=${CC:-cc}
if ! command -v "$cc" >/dev/null 2>&1; then
  echo "export-check: no C compiler '$cc' on PATH: the generated C cannot be checked (install one, or set CC)" >&2
  exit 1
fi
driver=tests/fixtures/export/replay.c
rm -rf "$out" && mkdir -p "$out"
awk 'BEGIN { print "t,r_x,r_y"; for (k = 0; k < 300; k++) { t = k * 0.01;
  printf "%.2f,%s,%s\n", t, (t >= 0.5 ? 0.1 : 0), (t >= 1.0 ? 0.05 : 0) } }' > "$out/step.csv"
"$bin" simulate --plant "$plant" --campaign "$campaign" --out-dir "$out/runs" \
  --controller "$kx" --controller "$ky" "$@" 2>/dev/null
"$bin" simulate --plant "$plant" --reference "$out/step.csv" -o "$out/runs/step.csv" \
  --controller "$kx" --controller "$ky" "$@" 2>/dev/null
"$bin" simulate --plant "$plant" --campaign "$campaign" --out-dir "$out/runs-first" "$@" 2>/dev/null
"$bin" simulate --plant "$plant" --reference "$out/step.csv" -o "$out/runs-first/step.csv" "$@" 2>/dev/null
# law NAME RUNS-FOLDER export-arguments…: exports, compiles, replays; prints the largest error.
law() {
  name=$1; runs=$2; shift 2
  "$bin" export --plant "$plant" --lang c --name "$name" -o "$out/$name" "$@"
  up=$(echo "$name" | tr a-z A-Z)
  "$cc" -std=c99 -Wall -Wextra -Werror -pedantic -O2 -DLAW_HEADER="\"$name.h\"" -DLAW="$name" \
    -DLAW_UP="$up" -I "$out/$name" "$driver" "$out/$name/$name.c" -lm -o "$out/$name/replay"
  "$out/$name/replay" "$out/$runs"/*.csv > "$out/$name/replay.txt"
  awk '{ if ($5 + 0 > m) m = $5 + 0 } END { printf "%.3e", m }' "$out/$name/replay.txt"
}
fail=0
for a in x y; do
  if [ "$a" = x ]; then k=$kx; else k=$ky; fi
  n=$(ls "$out/runs"/*.csv | wc -l)
  e=$(law "k$a" runs --controller "$k" "$@")
  echo "export-check: $a axis, first and second loop, f64: largest |F − F_csv| $e N over $n runs"
  awk -v e="$e" 'BEGIN { exit !(e + 0 <= 1e-9) }' || { echo "export-check: $a: above 1e-9 N (see $out/k$a/replay.txt)" >&2; fail=1; }
  e=$(law "f$a" runs-first --axis "$a" "$@")
  echo "export-check: $a axis, first loop alone, f64: largest |F − F_csv| $e N over $n runs"
  awk -v e="$e" 'BEGIN { exit !(e + 0 <= 1e-9) }' || { echo "export-check: $a: above 1e-9 N (see $out/f$a/replay.txt)" >&2; fail=1; }
  law "s$a" runs --controller "$k" --precision f32 "$@" > /dev/null
  real=$(sed -n 's/.*realisation: \([a-z ]*\)\..*/\1/p' "$out/s$a/s$a.h")
  awk -v a="$a" -v real="$real" '{ if ($1 ~ /step\.csv$/) s = $5 + 0; else if ($5 + 0 > m) m = $5 + 0; n++ }
    END { printf "export-check: %s axis, first and second loop, f32 (%s): largest |F − F_csv| %.3e N over the %d campaign runs, %.3e N on the clipping step\n", a, real, m, n - 1, s }' \
    "$out/s$a/replay.txt"
done
exit $fail
