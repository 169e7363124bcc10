#!/bin/bash
# crumple against LAMMPS on the same machine, the same sheets (README,
# Performance): bonded forces on a flat 40 000-node sheet, and the
# crumpled 39 511-node bench state with node-sphere contacts in a shell.
# Needs `lmp` (Debian: apt-get install lammps) and mpirun; run from the
# repository's root: bench/lammps/run.sh [ROUNDS]. Writes into
# target/lammps-bench/.
set -euo pipefail
rounds=${1:-3}
root=$(pwd)
crumple=$root/target/release/crumple
cargo build --release -q
"$crumple" bench --cases contacts --nodes 40000 --thread-counts 1 --repeats 1 > /dev/null  # makes the cached state
out=$root/target/lammps-bench
mkdir -p "$out" && cd "$out"
cp "$root"/bench/lammps/*.in .
python3 "$root/bench/lammps/flat_sheet.py" 200 200
cat > sq.toml <<'TOML'
[material]
youngs_modulus = 1e9
thickness = 1e-4
density = 1000.0
[sheet]
shape = "square"
side = 1.85e-2
nodes_across = 186
perturbation = 1e-6
[contacts]
kind = "spheres"
[confinement]
kind = "none"
[run]
max_steps = 1
[output]
snapshot_interval = 1
TOML
"$crumple" run --quiet sq.toml -o sheet --overwrite
python3 "$root/bench/lammps/crumpled_sheet.py" "$root/target/bench-cache/crumpled_40000_v4.bin" sheet/snapshots/snap_000000000.vtu
for r in $(seq "$rounds"); do
  for case in bonded contacts; do
    lmp -in $case.in -log none | grep "Loop time" | tail -1 | sed "s/^/lammps $case round $r: /"
    mpirun --allow-run-as-root -np 2 lmp -in $case.in -log none | grep "Loop time" | tail -1 | sed "s/^/lammps $case round $r: /"
  done
  "$crumple" bench --cases bonded,contacts --nodes 40000 --thread-counts 1,2 --repeats 3 | grep -E "bonded|contacts" | sed "s/^/crumple round $r: /"
done
