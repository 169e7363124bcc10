#!/bin/sh
# Thermal-membrane validation (thesis ch. 5, figs. 5.4–5.6; issue 5).
#
#   examples/validation/run_langevin.sh [OUT] [--quick]
#
# Runs the four configs of this folder one after another (each uses all
# threads; results are bit-identical for any thread count) into OUT
# (default langevin-validation/), then prints Rg/Rg0 vs T/κ, the unbinding
# temperature and the pressure slope α beside the thesis' targets
# (analyze_langevin.py, python3 standard library only). --quick runs every
# config for a tenth of its steps (a smoke test of the pipeline; the numbers
# mean nothing). Wall times go to OUT/times.txt.
set -eu
here=$(dirname "$0")
out=langevin-validation
quick=0
for arg in "$@"; do
  case "$arg" in
    --quick) quick=1 ;;
    -*) echo "unknown option $arg" >&2; exit 2 ;;
    *) out=$arg ;;
  esac
done
bin=${CRUMPLE:-target/release/crumple}
[ -x "$bin" ] || cargo build --release
mkdir -p "$out"
: > "$out/times.txt"
for name in phantom:phantom_heating selfavoiding:selfavoiding_heating fold:fold_unbinding confined:confined_pressure; do
  dir=${name%%:*}
  cfg=$here/${name#*:}.toml
  if [ "$quick" = 1 ]; then
    # a tenth of the steps: the ramp (max_steps) or the hold (hold_steps)
    sed -e 's/^max_steps = \([0-9]*\)0 /max_steps = \1 /' -e 's/^hold_steps = \([0-9]*\)0 /hold_steps = \1 /' "$cfg" > "$out/$dir.quick.toml"
    cfg=$out/$dir.quick.toml
  fi
  start=$(date +%s)
  rc=0
  "$bin" run "$cfg" -o "$out/$dir" --overwrite --quiet || rc=$?
  [ "$rc" = 0 ] || echo "$dir: crumple exited with status $rc (the time series up to the stop is analysed)"
  end=$(date +%s)
  echo "$dir $((end - start)) s (exit $rc)" | tee -a "$out/times.txt"
done
python3 "$here/analyze_langevin.py" "$out"
