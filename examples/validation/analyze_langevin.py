#!/usr/bin/env python3
"""Analysis of the thermal-membrane validation runs (thesis ch. 5).

    python3 examples/validation/analyze_langevin.py ROOT
    python3 examples/validation/analyze_langevin.py --phantom RUN...
    python3 examples/validation/analyze_langevin.py --fold-holds RUN...

ROOT holds the run folders written by run_langevin.sh: phantom/,
selfavoiding/, fold/, confined/ (missing ones are skipped). Each is read
from its timeseries.csv and config.resolved.toml (κ = [derived]
bending_modulus, h, W). Python standard library only. Prints the numbers
beside the thesis' targets and writes ROOT/langevin_report.json.

* phantom, selfavoiding: Rg/Rg0 vs T/κ (Rg0 = Rg of the first row, the flat
  sheet at T = 0), in bins of 0.25 κ; for the phantom the crumpling
  temperature as the first bin with Rg/Rg0 < 0.8 and as the bin of the
  steepest drop and where the binned Rg/Rg0 crosses 0.5 (interpolated
  between bin centres; target 2.6 κ); for both the slope of a least-squares line
  Rg/Rg0 = a + s T/κ over T ≤ 2.5 κ, and the thesis' form, the line through
  Rg/Rg0 = 1 at T = 0, Rg/Rg0 = 1 + s₁ T/κ, over T ≤ 2.5 κ and over the whole
  ramp (self-avoiding target s = −0.10).
* fold: E_A/(W A/2) vs T (A the sheet area); the unbinding temperature as the
  first bin whose mean adhesion energy is above −5 % of the T = 0 value
  (the fold has opened) beside T* = 2√(κ W h²).
* confined: rows of the hold (shell at its final radius); P = P₀ + c T by
  least squares, α = c κ / P₀ (target α ≈ 2).

With --phantom, each RUN folder is analysed as a phantom heating run and a
table of the crumpling temperatures is printed (a seed, size or ramp scan).

With --fold-holds, each RUN folder is a folded adhesive sheet held at one
temperature (fold_hold.toml): E_A/(W A/2) averaged over each tenth of the
hold, the last value, and bound/open (open: the last tenth's mean above
−0.05, i.e. less than 5 % of a perfect half-over-half fold's adhesion
W A/2 is left; a hot open sheet keeps a few per cent in passing
self-contacts), beside W h²/κ, the fold's size L/L* (L = sheet.diagonal,
else the diagonal of a hexagon of the sheet's area; L* = 3π√(3κ/2W), the
thesis' smallest stable fold), the node count and T/T*, sorted by W, L/L*,
nodes, then T; then, per such series, the warmest bound and the coolest
open hold (the opening's bracket), also in units of √(κWh²) (the thesis' T*
is 2 of them at every W; fold_hold_Whalf/_W2/_W4.toml scan W at L/h = 50,
fold_hold_Whalf_L71/_W2_L35.toml at L/L* = 2.2).
"""

import csv
import json
import math
import os
import sys
import tomllib


def load(run):
    with open(os.path.join(run, "config.resolved.toml"), "rb") as f:
        cfg = tomllib.load(f)
    rows = []
    with open(os.path.join(run, "timeseries.csv")) as f:
        for r in csv.DictReader(f):
            rows.append({k: float(v) for k, v in r.items()})
    return cfg, rows


def bins(xs, ys, width):
    acc = {}
    for x, y in zip(xs, ys):
        if math.isfinite(x) and math.isfinite(y):
            acc.setdefault(int(x / width), []).append(y)
    return [((k + 0.5) * width, sum(v) / len(v), len(v)) for k, v in sorted(acc.items())]


def line(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    b = sxy / sxx
    a = my - b * mx
    res = sum((y - a - b * x) ** 2 for x, y in zip(xs, ys))
    se_b = math.sqrt(res / max(n - 2, 1) / sxx) if n > 2 else float("nan")
    return a, b, se_b


def crossing(b, level):
    """T where the binned curve first falls below level (linear between bin centres)."""
    for (x0, y0, _), (x1, y1, _) in zip(b, b[1:]):
        if y0 >= level > y1:
            return x0 + (x1 - x0) * (y0 - level) / (y0 - y1)
    return None


def gyration(run, phantom):
    cfg, rows = load(run)
    kappa = cfg["derived"]["bending_modulus"]
    rg0 = rows[0]["radius_of_gyration"]
    t = [r["bath_temperature"] / kappa for r in rows]
    q = [r["radius_of_gyration"] / rg0 for r in rows]
    b = bins(t, q, 0.25)
    print(f"  {'T/κ':>5} {'Rg/Rg0':>8} {'T_kin/κ':>8}")
    tk = bins(t, [r["kinetic_temperature"] / kappa for r in rows], 0.25)
    for (x, y, _), (_, k, _) in zip(b, tk):
        print(f"  {x:5.2f} {y:8.4f} {k:8.3f}")
    sel = [(x, y) for x, y in zip(t, q) if x <= 2.5]
    a, s, se = line([x for x, _ in sel], [y for _, y in sel])
    out = {"Rg0": rg0, "bins": [[x, y] for x, y, _ in b], "fit_intercept": a, "fit_slope": s, "fit_slope_se": se}
    print(f"  linear fit over T ≤ 2.5 κ: Rg/Rg0 = {a:.4f} {s:+.4f}(±{se:.4f}) T/κ", end="")
    print("   [self-avoiding target: 1 − 0.10 T/κ]" if not phantom else "")
    # The thesis' form: a line through Rg/Rg0 = 1 at T = 0.
    for key, tmax in (("slope_through_1_to_2.5", 2.5), ("slope_through_1_all", max(t))):
        pts = [(x, y) for x, y in zip(t, q) if x <= tmax]
        out[key] = sum(x * (y - 1.0) for x, y in pts) / sum(x * x for x, _ in pts)
        print(f"  line through 1 over T ≤ {tmax:.2f} κ: Rg/Rg0 = 1 {out[key]:+.4f} T/κ")
    if phantom:
        below = next((x for x, y, _ in b if y < 0.8), None)
        drops = [(b[i + 1][1] - b[i][1], 0.5 * (b[i][0] + b[i + 1][0])) for i in range(len(b) - 1)]
        steep = min(drops)[1] if drops else None
        half = crossing(b, 0.5)
        out.update({"T_below_0.8": below, "T_steepest_drop": steep, "T_half": half, "Rg_over_Rg0_final": b[-1][1]})
        fmt = lambda v: "not reached" if v is None else f"{v:.2f} κ"
        print(f"  first bin with Rg/Rg0 < 0.8: {fmt(below)};  steepest drop at {fmt(steep)};  "
              f"Rg/Rg0 = 0.5 crossed at {fmt(half)}   [target ≈ 2.6 κ]")
    return out


def adhesion_constants(cfg):
    """κ, W, the sheet area and T* = 2√(κ W h²) of a resolved config."""
    d = cfg["derived"]
    kappa, h, w = d["bending_modulus"], cfg["material"]["thickness"], cfg["contacts"]["adhesion"]
    return kappa, w, d["sheet_area"], 2.0 * math.sqrt(kappa * w * h * h)


def fold(run):
    cfg, rows = load(run)
    kappa, w, area, tstar = adhesion_constants(cfg)
    t = [r["bath_temperature"] / kappa for r in rows]
    ea = [r["adhesion"] / (w * area / 2) for r in rows]
    b = bins(t, ea, 0.1)
    e0 = sum(e for x, e in zip(t, ea) if x < 0.1) / max(1, sum(1 for x in t if x < 0.1))
    print(f"  T* = 2√(κWh²) = {tstar / kappa:.3f} κ;  E_A(T≈0)/(WA/2) = {e0:.3f}")
    print(f"  {'T/κ':>5} {'E_A/(WA/2)':>11} {'T/T*':>6}")
    for x, y, _ in b:
        print(f"  {x:5.2f} {y:11.4f} {x * kappa / tstar:6.2f}")
    open_at = next((x for x, y, _ in b if y > 0.05 * e0), None)
    half = next((x for x, y, _ in b if y > 0.5 * e0), None)
    fmt = lambda v: "not reached" if v is None else f"{v:.2f} κ = {v * kappa / tstar:.2f} T*"
    print(f"  adhesion at half its T=0 value: {fmt(half)};  fold open (|E_A| < 5 %): {fmt(open_at)}   [target T* = {tstar / kappa:.2f} κ]")
    return {"T_star": tstar / kappa, "E_A0": e0, "T_half": half, "T_open": open_at, "bins": [[x, y] for x, y, _ in b]}


def fold_hold(run):
    cfg, rows = load(run)
    kappa, w, area, tstar = adhesion_constants(cfg)
    t = [r["time"] for r in rows]
    ea = [r["adhesion"] / (w * area / 2) for r in rows]
    end = t[-1]
    tenths = []
    for k in range(10):
        seg = [e for x, e in zip(t, ea) if k * end / 10 <= x < (k + 1) * end / 10 or (k == 9 and x == end)]
        tenths.append(sum(seg) / len(seg) if seg else float("nan"))
    temp = rows[-1]["bath_temperature"] / kappa
    state = "open" if tenths[-1] > -0.05 else "bound"
    diagonal = cfg.get("sheet", {}).get("diagonal") or math.sqrt(8.0 * area / (3.0 * math.sqrt(3.0)))
    l_star = 3.0 * math.pi * math.sqrt(3.0 * kappa / (2.0 * w))
    return {"run": run, "T": temp, "T_over_Tstar": temp * kappa / tstar, "hold_ms": end * 1e3,
            "tenths": tenths, "last": ea[-1], "state": state,
            "W_h2_over_kappa": (tstar / (2 * kappa)) ** 2,
            "L_over_Lstar": diagonal / l_star, "nodes": int(cfg["derived"].get("nodes", 0))}


def series(o):
    """The W, fold size and lattice a fold hold belongs to."""
    return (round(o["W_h2_over_kappa"], 3), round(o["L_over_Lstar"], 2), o["nodes"])


def confined(run):
    cfg, rows = load(run)
    kappa = cfg["derived"]["bending_modulus"]
    rmin = min(r["radius_ratio"] for r in rows)
    hold = [r for r in rows if r["radius_ratio"] <= rmin * (1 + 1e-12)]
    if len(hold) < 3:
        print("  no hold phase found")
        return {}
    t = [r["bath_temperature"] / kappa for r in hold]
    p = [r["pressure"] for r in hold]
    p0, c, se = line(t, p)
    alpha = c / p0
    print(f"  hold at R/R0 = {rmin:.4f}, Φ = {hold[0]['volume_fraction']:.3f}, V/V0 = {rmin ** 3:.4f}; T/κ {t[0]:.2f} → {t[-1]:.2f}, {len(hold)} rows")
    print(f"  {'T/κ':>5} {'P (Pa)':>10} {'P/P0':>6}")
    for x, y, _ in bins(t, p, 0.1):
        print(f"  {x:5.2f} {y:10.4e} {y / p0:6.3f}")
    print(f"  fit P = P0 (1 + α T/κ): P0 = {p0:.4e} Pa, α = {alpha:.2f} ± {se / abs(p0):.2f}   [target α ≈ 2]")
    return {"radius_ratio": rmin, "V_over_V0": rmin ** 3, "phi": hold[0]["volume_fraction"], "P0": p0, "alpha": alpha,
            "alpha_se": se / abs(p0), "T_range": [t[0], t[-1]]}


def main():
    if len(sys.argv) >= 3 and sys.argv[1] == "--phantom":
        # any number of phantom run folders (a seed, size or ramp-rate scan)
        rows = []
        for run in sys.argv[2:]:
            print(f"{run}:")
            o = gyration(run, True)
            rows.append((run, o["T_half"], o["T_steepest_drop"], o["T_below_0.8"], o["Rg_over_Rg0_final"]))
        fmt = lambda v: "  –  " if v is None else f"{v:5.2f}"
        print(f"{'run':<40} {'Rg/Rg0=0.5':>10} {'steepest':>8} {'<0.8':>6} {'final':>6}")
        for run, h, st, b8, fin in rows:
            print(f"{run:<40} {fmt(h):>10} {fmt(st):>8} {fmt(b8):>6} {fin:6.3f}")
        return
    if len(sys.argv) >= 3 and sys.argv[1] == "--fold-holds":
        holds = sorted((fold_hold(run) for run in sys.argv[2:]), key=lambda o: (series(o), o["T"]))
        print(f"{'run':<28} {'Wh²/κ':>6} {'L/L*':>5} {'nodes':>5} {'T/κ':>5} {'T/T*':>5} {'ms':>5}  E_A/(WA/2) by tenths of the hold{'':<24} {'last':>6}  state")
        for o in holds:
            tn = " ".join(f"{v:5.2f}" for v in o["tenths"])
            print(f"{o['run']:<28} {o['W_h2_over_kappa']:6.3f} {o['L_over_Lstar']:5.2f} {o['nodes']:5d} {o['T']:5.2f} {o['T_over_Tstar']:5.2f} {o['hold_ms']:5.2f}  {tn} {o['last']:6.2f}  {o['state']}")
        # Per series (adhesion strength, fold size, lattice): the opening
        # lies between the warmest bound hold and the coolest open one,
        # given also in units of √(κWh²) (the thesis: T* ≈ 2√(κWh²), i.e. 2
        # in these units at every W).
        groups = {}
        for o in holds:
            groups.setdefault(series(o), []).append(o)
        for (w, size, nodes), group in sorted(groups.items()):
            bound = max((o["T"] for o in group if o["state"] == "bound"), default=None)
            opened = min((o["T"] for o in group if o["state"] == "open"), default=None)
            unit = math.sqrt(w)  # √(κWh²)/κ
            fmt = lambda v: "–" if v is None else f"{v:.3f} κ ({v / unit:.2f} √(κWh²))"
            print(f"Wh²/κ = {w:.3f}, L/L* = {size:.2f}, {nodes} nodes: bound up to {fmt(bound)}, open from {fmt(opened)}   [T* = 2√(κWh²) = {2 * unit:.3f} κ]")
        return
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    root = sys.argv[1]
    report = {}
    for name, title, fn in [
        ("phantom", "phantom membrane heated (fig. 5.5)", lambda r: gyration(r, True)),
        ("selfavoiding", "self-avoiding membrane heated (fig. 5.5)", lambda r: gyration(r, False)),
        ("fold", "folded adhesive membrane heated (fig. 5.4)", fold),
        ("confined", "confined membrane at fixed radius heated (fig. 5.6)", confined),
    ]:
        run = os.path.join(root, name)
        if not os.path.exists(os.path.join(run, "timeseries.csv")):
            continue
        print(f"{name}: {title}")
        report[name] = fn(run)
        try:
            with open(os.path.join(run, "summary.json")) as f:
                s = json.load(f)
            report[name]["summary"] = {k: s.get(k) for k in ("status", "wall_time_s", "steps", "nodes")}
        except (OSError, ValueError):
            pass
    if not report:
        print(f"no runs under {root}", file=sys.stderr)
        sys.exit(2)
    with open(os.path.join(root, "langevin_report.json"), "w") as f:
        json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
