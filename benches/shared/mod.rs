//! What the benches share: the median of timings and the reading of a bench's command line.

/// The median of `v` (the mean of the two middle values for an even count), NaN sorted last
/// (`f64::total_cmp`) rather than a panic; NaN for an empty `v`.
#[allow(dead_code)]
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len().is_multiple_of(2) {
        0.5 * (v[m - 1] + v[m])
    } else {
        v[m]
    }
}

/// The smallest and the largest of `v` (infinities for an empty `v`).
#[allow(dead_code)]
pub fn extremes(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

/// A bench's command line, `cargo bench --bench NAME -- [WORD…] [--switch] [--flag VALUE]`:
/// positional words, switches, and flags that take a value. Anything it cannot read (an unknown
/// flag, a flag without its value, a value that is not what the flag takes) ends the bench with
/// the problem and the usage line, exit status 2, before any work.
#[allow(dead_code)]
pub struct Args {
    words: Vec<String>,
    usage: &'static str,
    /// The flags that take a value, each with what the value is (for the error).
    valued: &'static [(&'static str, &'static str)],
}

#[allow(dead_code)]
impl Args {
    /// The process's arguments after the program's name, without the `--bench` cargo adds.
    /// `switches`: the flags that take no value.
    pub fn from_env(
        usage: &'static str,
        valued: &'static [(&'static str, &'static str)],
        switches: &[&str],
    ) -> Args {
        let words: Vec<String> = std::env::args()
            .skip(1)
            .filter(|a| a != "--bench")
            .collect();
        let args = Args {
            words,
            usage,
            valued,
        };
        let mut k = 0;
        while k < args.words.len() {
            let w = &args.words[k];
            if args.valued.iter().any(|(f, _)| f == w) {
                k += 1;
            } else if w.starts_with("--") && !switches.contains(&w.as_str()) {
                args.fail(&format!("unknown flag {w}"));
            }
            k += 1;
        }
        args
    }

    /// End the bench: `message`, then the usage line.
    pub fn fail(&self, message: &str) -> ! {
        eprintln!("{message}\nusage: cargo bench --bench {}", self.usage);
        std::process::exit(2)
    }

    /// Whether the switch `name` is given.
    pub fn switch(&self, name: &str) -> bool {
        self.words.iter().any(|w| w == name)
    }

    fn what(&self, name: &str) -> &'static str {
        self.valued
            .iter()
            .find(|(f, _)| *f == name)
            .map_or("a value", |(_, w)| w)
    }

    /// The value after the flag `name`, if the flag is given.
    pub fn text(&self, name: &str) -> Option<&str> {
        let at = self.words.iter().position(|w| w == name)?;
        match self.words.get(at + 1) {
            Some(v) => Some(v.as_str()),
            None => self.fail(&format!("{name} takes {}", self.what(name))),
        }
    }

    /// The positive finite number after the flag `name`, if the flag is given.
    pub fn positive(&self, name: &str) -> Option<f64> {
        let v = self.text(name)?;
        Some(
            positive(v).unwrap_or_else(|| {
                self.fail(&format!("{name} takes {}, got {v:?}", self.what(name)))
            }),
        )
    }

    /// The comma-separated positive numbers after the flag `name` (empty without the flag).
    pub fn list(&self, name: &str) -> Vec<f64> {
        let Some(v) = self.text(name) else {
            return Vec::new();
        };
        v.split(',')
            .map(|t| {
                positive(t).unwrap_or_else(|| {
                    self.fail(&format!("{name} takes {}, got {v:?}", self.what(name)))
                })
            })
            .collect()
    }

    /// The words that are neither flags nor the values of flags, in order.
    pub fn positional(&self) -> Vec<&str> {
        let mut out = Vec::new();
        let mut k = 0;
        while k < self.words.len() {
            let w = self.words[k].as_str();
            if self.valued.iter().any(|(f, _)| *f == w) {
                k += 1;
            } else if !w.starts_with("--") {
                out.push(w);
            }
            k += 1;
        }
        out
    }

    /// The positional word at `index` read as `T` (what it is: `what`), `default` without it.
    pub fn at<T: std::str::FromStr>(&self, index: usize, what: &str, default: T) -> T {
        match self.positional().get(index) {
            None => default,
            Some(w) => w.parse().unwrap_or_else(|_| {
                self.fail(&format!("argument {} is {what}, got {w:?}", index + 1))
            }),
        }
    }
}

/// `text` as a positive finite number.
fn positive(text: &str) -> Option<f64> {
    text.parse::<f64>()
        .ok()
        .filter(|x| x.is_finite() && *x > 0.0)
}

/// `scenes/bench_block.toml` with its block `n` particles on a side (spacing 0.02 m) in a box
/// `n·0.02` wide and 5 % taller.
#[allow(dead_code)]
pub fn block(n: usize) -> macsph_solver::scene::Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bench_block.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let side = 0.02 * n as f64;
    let text = text
        .replace(
            "max = [0.8, 0.84, 0.8]",
            &format!("max = [{side}, {}, {side}]", 1.05 * side),
        )
        .replace(
            "max = [0.8, 0.8, 0.8]",
            &format!("max = [{side}, {side}, {side}]"),
        );
    macsph_solver::scene::Scene::from_text(&text).unwrap_or_else(|e| panic!("{e}"))
}
