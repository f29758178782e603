//! The scene parser never panics and never hangs, whatever it is given: a deterministic
//! mutation fuzzer over the bundled scenes and the corpus in `crates/solver/tests/fuzz_corpus/` (byte flips,
//! insertions and deletions, line swaps and duplications, numbers replaced by extreme values),
//! plus scenes generated from the schema's own vocabulary. Every input that once crashed or
//! hung the parser is kept in the corpus and replayed by `the_corpus_parses_without_panic`.

mod common;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use macsph_solver::scene::Scene;

/// A hang, not a speed limit: a parse that takes this long is stuck in a loop the size of
/// its input's numbers (a valid scene parses in well under a millisecond).
const HANG: Duration = Duration::from_secs(20);

/// splitmix64: small, seedable, and the same on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Parse `text`, turning a panic or a hang into a test failure that names the input; true
/// when the scene was accepted.
fn parse_safely(text: &str, what: &str) -> bool {
    let t0 = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| Scene::from_text(text).map(|_| ())));
    let took = t0.elapsed();
    if let Err(panic) = result {
        let msg = panic
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        panic!("the scene parser panicked ({msg}) on {what}:\n{text}");
    }
    assert!(
        took < HANG,
        "the scene parser took {took:?} on {what}:\n{text}"
    );
    matches!(result, Ok(Ok(())))
}

fn seeds() -> Vec<String> {
    let mut v: Vec<String> = common::toml_files(&common::repo("scenes"))
        .into_iter()
        .chain(common::toml_files(&common::repo(
            "crates/solver/tests/fuzz_corpus",
        )))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    v.sort();
    v
}

/// Values that stress validation: extremes, non-finite, wrong types, absurdly small lengths.
const VALUES: &[&str] = &[
    "0",
    "-0.0",
    "1e-30",
    "1e-9",
    "-1",
    "1e38",
    "3.4e38",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "true",
    "\"x\"",
    "[]",
    "{}",
    "[1.0, 2.0]",
    "[0.0, 0.0, 0.0]",
    "[1e38, -1e38, nan]",
    "{ min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 1.0] }",
    "{ center = [0.5, 0.5, 0.5], radius = 1e-30 }",
    "\"mac\"",
    "\"mixed\"",
    "1979-05-27T07:32:00Z",
];

/// Fragments of the schema's vocabulary, for insertions and generated scenes.
const KEYS: &[&str] = &[
    "mode",
    "min",
    "max",
    "spacing",
    "h",
    "reorder_every",
    "rest_density",
    "speed_of_sound",
    "p0",
    "viscosity",
    "clamp_negative_pressure",
    "name",
    "box",
    "sphere",
    "velocity",
    "hydrostatic",
    "cfl",
    "max_dt",
    "end",
    "diffusion",
    "shepard_every",
    "gravity",
    "wall_friction",
    "x",
    "z",
    "cell_size",
    "gamma",
    "poisson",
    "tolerance",
    "sor_omega",
    "max_iterations",
    "wall",
    "lid_velocity",
    "limit",
    "depth",
    "set",
    "acceleration",
    "start",
    "fps",
];

const TABLES: &[&str] = &[
    "[container]",
    "[[solid]]",
    "[particles]",
    "[fluid]",
    "[[block]]",
    "[time]",
    "[density]",
    "[effects]",
    "[[gauge]]",
    "[mac]",
    "[mac.walls]",
    "[mixed]",
    "[[force]]",
    "[output]",
    "[[container]]",
    "[block]",
    "[",
    "[[",
    "]]",
];

fn is_number_char(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'.' | b'-' | b'+' | b'e' | b'E')
}

/// One random mutation of `text`.
fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut bytes = text.as_bytes().to_vec();
    let n = bytes.len().max(1);
    match rng.below(9) {
        0 => {
            // Flip a bit.
            if !bytes.is_empty() {
                let i = rng.below(n);
                bytes[i] ^= 1 << rng.below(8);
            }
        }
        1 => {
            // Insert a random byte.
            let i = rng.below(n + 1).min(bytes.len());
            bytes.insert(i, rng.next() as u8);
        }
        2 => {
            // Delete a range.
            if !bytes.is_empty() {
                let i = rng.below(n);
                let len = 1 + rng.below(16);
                bytes.drain(i..(i + len).min(bytes.len()));
            }
        }
        3 | 4 => {
            // Replace a number by an extreme value.
            let starts: Vec<usize> = (0..bytes.len())
                .filter(|&i| bytes[i].is_ascii_digit() && (i == 0 || !is_number_char(bytes[i - 1])))
                .collect();
            if !starts.is_empty() {
                let i = *rng.pick(&starts);
                let mut j = i;
                while j < bytes.len() && is_number_char(bytes[j]) {
                    j += 1;
                }
                let v = rng.pick(VALUES).as_bytes().to_vec();
                bytes.splice(i..j, v);
            }
        }
        5 | 6 => {
            // Swap, duplicate or drop lines.
            let mut lines: Vec<&str> = text.lines().collect();
            if !lines.is_empty() {
                let (a, b) = (rng.below(lines.len()), rng.below(lines.len()));
                match rng.below(3) {
                    0 => lines.swap(a, b),
                    1 => lines.insert(b, lines[a]),
                    _ => {
                        lines.remove(a);
                    }
                }
            }
            return lines.join("\n");
        }
        7 => {
            // Insert a table header or a `key = value` line.
            let line = if rng.below(2) == 0 {
                rng.pick(TABLES).to_string()
            } else {
                format!("{} = {}", rng.pick(KEYS), rng.pick(VALUES))
            };
            let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
            let at = rng.below(lines.len() + 1);
            lines.insert(at, line);
            return lines.join("\n");
        }
        _ => {
            // Deep nesting.
            let depth = 1 + rng.below(3000);
            let i = rng.below(n + 1).min(bytes.len());
            let s = format!("deep = {}1{}\n", "[".repeat(depth), "]".repeat(depth));
            bytes.splice(i..i, s.into_bytes());
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// A scene made of random tables and `key = value` lines from the schema's vocabulary.
fn generate(rng: &mut Rng) -> String {
    let mut out = String::new();
    for _ in 0..1 + rng.below(12) {
        out += *rng.pick(TABLES);
        out += "\n";
        for _ in 0..rng.below(6) {
            out += &format!("{} = {}\n", rng.pick(KEYS), rng.pick(VALUES));
        }
    }
    out
}

#[test]
fn mutated_bundled_scenes_never_panic_or_hang() {
    let seeds = seeds();
    assert!(
        seeds.len() >= 10,
        "bundled scenes and corpus: {}",
        seeds.len()
    );
    let mut rng = Rng(0x5EED_0001);
    let mut accepted = 0;
    let cases = 6000;
    for case in 0..cases {
        let base = rng.pick(&seeds).clone();
        let mut text = base;
        for _ in 0..1 + rng.below(4) {
            text = mutate(&mut rng, &text);
        }
        accepted += parse_safely(&text, &format!("mutation case {case}")) as usize;
    }
    // Mutations must reach validation, not only the TOML syntax check: a fair share of them
    // still makes a valid scene.
    eprintln!("{accepted} of {cases} mutated scenes accepted");
    assert!(accepted > cases / 20, "only {accepted} of {cases} accepted");
}

#[test]
fn generated_scenes_never_panic_or_hang() {
    let mut rng = Rng(0x5EED_0002);
    for case in 0..6000 {
        let text = generate(&mut rng);
        let _ = parse_safely(&text, &format!("generated case {case}"));
    }
}

#[test]
fn a_mac_scene_with_a_fine_spacing_is_refused_without_walking_its_lattice() {
    let text = std::fs::read_to_string(common::repo(
        "crates/solver/tests/fuzz_corpus/mac_fine_spacing.toml",
    ))
    .unwrap();
    let e = Scene::from_text(&text).expect_err("10^15 lattice points are refused");
    assert_eq!(e.field, "particles.spacing", "{e}");
}

#[test]
fn the_corpus_parses_without_panic() {
    for p in common::toml_files(&common::repo("crates/solver/tests/fuzz_corpus")) {
        let text = std::fs::read_to_string(&p).unwrap();
        let _ = parse_safely(&text, &p.display().to_string());
    }
}
