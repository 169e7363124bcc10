//! Property test of the config parser and validator: random TOML documents
//! (known and unknown keys, wrong types, huge, tiny, negative and
//! non-finite numbers, empty strings, broken syntax) never panic, and every
//! refusal names a key or the line where parsing failed. The generator is
//! seeded (splitmix64), so a failure is reproducible from its case number;
//! CI runs a bounded number of cases (CRUMPLE_FUZZ_CASES, default 20000).

use crumple::config::{Config, ConfigError};
use crumple::lattice::splitmix64;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = splitmix64(self.0);
        self.0
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[(self.next() % v.len() as u64) as usize]
    }
    fn chance(&mut self, p: f64) -> bool {
        ((self.next() >> 11) as f64 / (1u64 << 53) as f64) < p
    }
}

const SECTIONS: &[(&str, &[&str])] = &[
    ("material", &["youngs_modulus", "thickness", "density", "poisson_ratio"]),
    (
        "sheet",
        &[
            "shape",
            "width",
            "height",
            "side",
            "diagonal",
            "diameter",
            "nodes_across",
            "lattice_constant",
            "orientation",
            "perturbation",
            "seed",
            "elasticity",
            "masses",
        ],
    ),
    ("model", &["kind", "spring_constant", "hinge_constant"]),
    (
        "contacts",
        &["kind", "stiffness", "modulus", "skin", "adhesion", "friction"],
    ),
    (
        "confinement",
        &[
            "kind",
            "initial_radius",
            "shrink_speed",
            "stiffness",
            "stop_radius_ratio",
            "stop_volume_fraction",
            "stop_force",
        ],
    ),
    ("integrator", &["time_step", "safety", "damping"]),
    (
        "output",
        &[
            "timeseries_interval",
            "snapshot_interval",
            "snapshots",
            "checkpoint_interval",
            "flush_seconds",
        ],
    ),
    ("run", &["max_steps"]),
];

fn value(r: &mut Rng, key: &str) -> String {
    let numbers = [
        "0",
        "-1",
        "1",
        "3",
        "10",
        "56",
        "1000000",
        "-0.0",
        "1e-300",
        "1e300",
        "nan",
        "inf",
        "-inf",
        "1.0e9",
        "1.0e-4",
        "5.5e-3",
        "1000.0",
        "0.3",
        "0.5",
        "1.5",
        "2.0e-8",
        "18446744073709551615",
        "-9223372036854775808",
    ];
    let strings = [
        "\"\"",
        "\"square\"",
        "\"rectangle\"",
        "\"hexagon\"",
        "\"disk\"",
        "\"seung\"",
        "\"beam\"",
        "\"spheres\"",
        "\"triangles\"",
        "\"none\"",
        "\"sphere\"",
        "\"lattice\"",
        "\"continuum\"",
        "\"lumped\"",
        "\"uniform\"",
        "\"é\\u0000\"",
    ];
    let other = ["true", "false", "[]", "[1, 2]", "{ a = 1 }", "1979-05-27"];
    match r.next() % 10 {
        0..=5 => r.pick(&numbers).to_string(),
        6 | 7 if matches!(key, "shape" | "kind" | "elasticity" | "masses") => r.pick(&strings).to_string(),
        6 => r.pick(&strings).to_string(),
        _ => r.pick(&other).to_string(),
    }
}

fn document(r: &mut Rng) -> String {
    let mut s = String::new();
    // Start from a valid default most of the time, then damage it.
    if r.chance(0.5) {
        let base = include_str!("../examples/crumple.toml");
        for line in base.lines() {
            let key = line.split('=').next().unwrap_or("").trim();
            if r.chance(0.08) && line.contains('=') && !line.trim_start().starts_with('#') {
                s.push_str(&format!("{key} = {}\n", value(r, key)));
            } else if !r.chance(0.03) {
                s.push_str(line);
                s.push('\n');
            }
        }
    } else {
        for (sec, keys) in SECTIONS {
            if r.chance(0.85) {
                s.push_str(&format!("[{sec}]\n"));
                for k in *keys {
                    if r.chance(0.6) {
                        s.push_str(&format!("{k} = {}\n", value(r, k)));
                    }
                }
            }
        }
    }
    if r.chance(0.1) {
        s.push_str(&format!("unknown_key_{} = 1\n", r.next() % 100));
    }
    if r.chance(0.05) {
        s.push_str("[[broken\n");
    }
    if r.chance(0.05) {
        let cut = (r.next() as usize) % (s.len() + 1);
        s.truncate(s.floor_char_boundary(cut));
    }
    s
}

#[test]
fn random_configs_never_panic_and_errors_name_a_key() {
    let cases: u64 = std::env::var("CRUMPLE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20000);
    let known: Vec<&str> = SECTIONS.iter().map(|s| s.0).collect();
    let (mut ok, mut refused) = (0, 0);
    for case in 0..cases {
        let mut r = Rng(case.wrapping_mul(0x9E37_79B9) ^ 0xC0FFEE);
        let doc = document(&mut r);
        let result = std::panic::catch_unwind(|| Config::from_toml(&doc).and_then(|c| c.derive().map(|_| ())));
        match result {
            Err(_) => panic!("case {case} panicked on:\n{doc}"),
            Ok(Ok(())) => ok += 1,
            Ok(Err(e)) => {
                refused += 1;
                match &e {
                    ConfigError::Invalid { key, .. } => {
                        let section = key.split('.').next().unwrap();
                        assert!(
                            known.contains(&section),
                            "case {case}: error names no known key: {e}\n{doc}"
                        );
                    }
                    ConfigError::Parse(msg) => {
                        assert!(
                            msg.contains("line"),
                            "case {case}: parse error without a location: {e}\n{doc}"
                        );
                    }
                    ConfigError::Io { .. } => unreachable!(),
                }
            }
        }
    }
    eprintln!("{cases} random configs: {ok} accepted, {refused} refused, none panicked");
    assert!(ok > 0 && refused > 0, "the generator is not exploring both outcomes");
}
