//! Scenes for tests, built from what a test varies: a box container from the origin, a particle
//! spacing, and only the blocks, effects and fields the test names. Everything a test does not
//! set is the scene file's default.

use std::fmt::Write as _;

/// A scene's text under construction.
#[derive(Clone, Debug)]
pub struct SceneText {
    mode: Option<String>,
    container: [f32; 3],
    spacing: f32,
    /// `(table, line)`: a field of a table, in the order given (tables in first-use order).
    fields: Vec<(String, String)>,
    blocks: Vec<String>,
    gauges: Vec<String>,
}

/// A container from the origin to `max`, metres, filled at `spacing`, metres.
pub fn tank(max: [f32; 3], spacing: f32) -> SceneText {
    SceneText {
        mode: None,
        container: max,
        spacing,
        fields: Vec::new(),
        blocks: Vec::new(),
        gauges: Vec::new(),
    }
}

fn v3(a: [f32; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", a[0], a[1], a[2])
}

impl SceneText {
    /// `mode = "…"` (`sph`, `mac`, `mixed`).
    pub fn mode(mut self, mode: &str) -> Self {
        self.mode = Some(mode.to_string());
        self
    }

    /// `fluid.speed_of_sound`, m/s.
    pub fn sound(self, c0: f32) -> Self {
        self.field("fluid", &format!("speed_of_sound = {c0:?}"))
    }

    /// A box block named `name` from `min` to `max`, metres.
    pub fn block(mut self, name: &str, min: [f32; 3], max: [f32; 3]) -> Self {
        self.blocks.push(format!(
            "[[block]]\nname = \"{name}\"\nbox = {{ min = {}, max = {} }}\n",
            v3(min),
            v3(max)
        ));
        self
    }

    /// Gravity (the default, −9.81 m/s² in y).
    pub fn gravity(self) -> Self {
        self.effect("gravity = {}")
    }

    /// Artificial viscosity of coefficient `alpha`.
    pub fn viscosity(self, alpha: f32) -> Self {
        self.effect(&format!(
            "viscosity = {{ model = \"artificial\", alpha = {alpha:?} }}"
        ))
    }

    /// A line of `[effects]`.
    pub fn effect(self, line: &str) -> Self {
        self.field("effects", line)
    }

    /// `time.end`, seconds.
    pub fn end(self, seconds: f64) -> Self {
        self.field("time", &format!("end = {seconds:?}"))
    }

    /// A gauge named `name` at `(x, z)`, metres.
    pub fn gauge(mut self, name: &str, x: f32, z: f32) -> Self {
        self.gauges.push(format!(
            "[[gauge]]\nname = \"{name}\"\nx = {x:?}\nz = {z:?}\n"
        ));
        self
    }

    /// A pressure probe named `name` at `at`, metres, averaging over `filter` seconds if given.
    pub fn probe(mut self, name: &str, at: [f32; 3], filter: Option<f64>) -> Self {
        let filter = filter.map_or(String::new(), |t| format!("filter = {t:?}\n"));
        self.gauges.push(format!(
            "[[probe]]\nname = \"{name}\"\nat = {}\n{filter}",
            v3(at)
        ));
        self
    }

    /// A line `line` of the table `[table]`.
    pub fn field(mut self, table: &str, line: &str) -> Self {
        self.fields.push((table.to_string(), line.to_string()));
        self
    }

    /// The scene's TOML text.
    pub fn text(&self) -> String {
        let mut t = String::new();
        if let Some(m) = &self.mode {
            let _ = writeln!(t, "mode = \"{m}\"\n");
        }
        let _ = writeln!(
            t,
            "[container]\nmin = [0.0, 0.0, 0.0]\nmax = {}\n",
            v3(self.container)
        );
        let _ = writeln!(t, "[particles]\nspacing = {:?}", self.spacing);
        let mut tables: Vec<&str> = vec!["particles"];
        for (table, _) in &self.fields {
            if !tables.contains(&table.as_str()) {
                tables.push(table);
            }
        }
        for (k, table) in tables.iter().enumerate() {
            if k > 0 {
                let _ = writeln!(t, "\n[{table}]");
            }
            for (_, line) in self.fields.iter().filter(|(tb, _)| tb == table) {
                let _ = writeln!(t, "{line}");
            }
        }
        for b in self.blocks.iter().chain(&self.gauges) {
            let _ = write!(t, "\n{b}");
        }
        t
    }
}

/// A pool with a block named `left` above its floor, the set the control tests push: 0.3 ×
/// 0.3 × 0.1 m at 0.02 m, gravity, artificial viscosity 0.02.
pub fn pool_with_left() -> String {
    tank([0.3, 0.3, 0.1], 0.02)
        .sound(20.0)
        .block("pool", [0.0, 0.0, 0.0], [0.3, 0.1, 0.1])
        .block("left", [0.02, 0.04, 0.02], [0.1, 0.1, 0.08])
        .gravity()
        .viscosity(0.02)
        .end(10.0)
        .text()
}
