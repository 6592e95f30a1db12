#!/usr/bin/env bash
# glint against the peers that are installed (POV-Ray 3.7, Tachyon), side by side on the SPD
# standard scenes at 512 x 512 in one run: whole-process wall time, median of RUNS, and the ratio
# of the faster peer to glint; then the render phase alone (median of RUNS), all rays (shadow
# rays included) per second, glint against POV-Ray's own "Trace Time" and ray counts. The
# programs take turns run by run (see below). Usage:
# benches/peers.sh [SPD_DIR] [THREADS] [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
spd=$(realpath "${1:-../shared/scenes/spd}")
threads=${2:-$(nproc)}
runs=${3:-3}
[ -d "$spd" ] || { echo "no SPD scenes at $spd: skipped" >&2; exit 0; }
cargo build --release --quiet
glint=$(realpath target/release/glint)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The median of the numbers on standard input, one a line.
mid() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
# Wall seconds of running "$@" once, its output to $tmp/out.log; a program that fails stops the
# script (its output shown), rather than giving a time for nothing. The clock is bash's own
# $EPOCHREALTIME: timed through `date`, the start of the second `date` process would fall inside
# every interval (about 2 ms), a constant that makes every ratio look closer to 1 than it is.
export LC_ALL=C # $EPOCHREALTIME's decimal point follows the locale
[ -n "${EPOCHREALTIME:-}" ] || { echo "peers.sh needs bash 5 (\$EPOCHREALTIME)" >&2; exit 1; }
wall() {
  local t0 t1 rc=0
  t0=$EPOCHREALTIME; "$@" >"$tmp/out.log" 2>&1 || rc=$?; t1=$EPOCHREALTIME
  if [ "$rc" -ne 0 ]; then echo "peers.sh: $1 failed ($rc):" >&2; cat "$tmp/out.log" >&2; exit 1; fi
  awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.4f\n", b - a}'
}
# POV-Ray on scene file $1: 512 x 512, no anti-aliasing, full quality, the SPD camera include.
pov_run() { povray +I"$1" +O"$tmp/p.png" +W512 +H512 -A +Q8 +WT"$threads" -D +FN +HI"$spd/pov/whitted.inc"; }
have() { command -v "$1" >/dev/null 2>&1; }
echo "| scene | glint s | POV-Ray s | Tachyon s | faster peer / glint |"
echo "|---|---|---|---|---|"
: > "$tmp/phase"
for s in balls gears mount rings teapot tetra tree; do
  nff="$spd/${s}_std.nff"; pov="$spd/pov/${s}_std.pov"
  [ "$s" = teapot ] && nff="$spd/teapot_12.nff" && pov="$spd/pov/teapot_12.pov"
  # The programs take turns, run by run, so that the host's drift (20-40% from one minute to
  # the next on the CI kind of machine) falls on all of them alike: glint's whole process, then
  # POV-Ray's (its log gives the trace time and ray counts), Tachyon's, and glint once more with
  # its statistics for the render phase (kept apart, so that writing them is not in the first).
  : > "$tmp/g"; : > "$tmp/p"; : > "$tmp/t"; : > "$tmp/gs"; : > "$tmp/ps"
  for _ in $(seq "$runs"); do
    wall "$glint" render "$nff" -o "$tmp/g.png" --threads "$threads" --quiet >> "$tmp/g"
    if have povray && [ -f "$pov" ]; then
      wall pov_run "$pov" >> "$tmp/p"
      tr '\r' '\n' < "$tmp/out.log" > "$tmp/p.log"
      sed -n 's/.*Trace Time:.*(\([0-9.]*\) seconds).*/\1/p' "$tmp/p.log" | tail -1 >> "$tmp/ps"
    fi
    if have tachyon; then
      wall tachyon "$nff" -o "$tmp/t.tga" -res 512 512 -numthreads "$threads" >> "$tmp/t"
    fi
    "$glint" render "$nff" -o "$tmp/g.png" --threads "$threads" --quiet --stats-json "$tmp/g.json"
    awk -F'[:,]' '/"render"/ {print $2}' "$tmp/g.json" >> "$tmp/gs"
  done
  g=$(mid < "$tmp/g"); p=-; t=-; tw=
  [ -s "$tmp/p" ] && p=$(mid < "$tmp/p")
  if [ -s "$tmp/t" ]; then
    t=$(mid < "$tmp/t")
    # Tachyon is compared only where its image is right; on gears it renders every pixel white. Its TGA is uncompressed 24-bit (an 18-byte header): white when no byte is not 0xff.
    if [ "$(tail -c +19 "$tmp/t.tga" | tr -d '\377' | wc -c)" -eq 0 ]; then tw=" (image all white: left out)"; fi
  fi
  best=$(printf '%s\n%s\n' "$p" "$([ -z "$tw" ] && echo "$t" || echo -)" | grep -v '^-$' | sort -g | head -1)
  ratio=-
  [ -n "$best" ] && ratio=$(awk -v a="$best" -v b="$g" 'BEGIN {printf "%.2f", a / b}')
  printf '| %s | %s | %s | %s%s | %s |\n' "$s" "$g" "$p" "$t" "$tw" "$ratio"
  # The render phase: glint's own statistics, and POV-Ray's (rays, shadow ray tests, trace time).
  gsec=$(mid < "$tmp/gs")
  grays=$(grep -A7 '"rays"' "$tmp/g.json" | awk -F'[:,]' '/"total"/ {print $2}')
  prays=-; psec=-
  if [ -s "$tmp/ps" ]; then
    psec=$(mid < "$tmp/ps")
    prays=$(awk '/^Rays:/ {r=$2} /^Shadow Ray Tests:/ {s=$4} END {print r + s}' "$tmp/p.log")
  fi
  echo "$s $grays $gsec $prays $psec" >> "$tmp/phase"
done
echo
echo "| scene | glint rays | glint render s | glint Mrays/s | POV-Ray rays | POV-Ray trace s | POV-Ray Mrays/s | glint / POV-Ray |"
echo "|---|---|---|---|---|---|---|---|"
while read -r s gr gs pr ps; do
  awk -v s="$s" -v gr="$gr" -v gs="$gs" -v pr="$pr" -v ps="$ps" 'BEGIN {
    gm = gr / gs / 1e6
    if (pr == "-" || ps == "-" || ps == 0) { printf "| %s | %d | %.3f | %.2f | - | - | - | - |\n", s, gr, gs, gm; exit }
    pm = pr / ps / 1e6
    printf "| %s | %d | %.3f | %.2f | %d | %.3f | %.2f | %.2f |\n", s, gr, gs, gm, pr, ps, pm, gm / pm }'
done < "$tmp/phase"
