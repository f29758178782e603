//! The command language of the console and the TCP port: one command
//! per line, words separated by blanks. Parsing checks the syntax and the numbers only; what
//! depends on the world (does the set exist, is the parameter declared) is checked by the
//! simulation thread when it drains the command ([`super::Controller`]).

use std::fmt;

use glam::Vec3;

use crate::geometry::Aabb;

/// The longest duration or step count a command accepts (guards against typos like `1e30`).
pub const MAX_DURATION: f64 = 1e6;
/// The most steps one `step` command advances.
pub const MAX_STEPS: u64 = 1_000_000;
pub use crate::effects::timed_force::MAX_ACCEL;

pub use crate::effects::timed_force::{Push, Until};
pub use crate::geometry::Region;

/// One command.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Push a set; replaces the force the set has.
    Force {
        set: String,
        push: Push,
        until: Until,
    },
    /// Stop the force on one set, or on every set.
    Stop { set: Option<String> },
    /// Stop stepping (commands are still drained).
    Pause,
    /// Step again.
    Resume,
    /// Advance a paused run this many steps.
    Step(u64),
    /// Make the next step stage by stage: the particles are recorded after every stage.
    StepStages,
    /// Change a named parameter ([`crate::params::Param`]).
    Set { param: String, value: f32 },
    /// A new set: the particles inside the region now.
    Select { name: String, region: Region },
    /// Sets, active forces, parameters.
    List,
    /// Write a checkpoint of the world now (into the run's checkpoint folder).
    Checkpoint,
    /// End the run before the next step; outputs are finished.
    Quit,
    /// The command summary (answered by the source, never queued).
    Help,
}

/// A line that is not a command, with what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError(pub String);

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for ParseError {}

/// The one-line command summary `help` answers.
pub const HELP: &str = "commands: force SET [accel|newton] X Y Z [for SECONDS] (accel: m/s², \
the default; newton: N over the set's mass) | stop [SET] | pause | resume | step [N] | \
step --stages | \
set PARAM VALUE | select NAME box X0 Y0 Z0 X1 Y1 Z1 | select NAME sphere CX CY CZ R | list | \
checkpoint | help | quit";

fn err<T>(msg: impl Into<String>) -> Result<T, ParseError> {
    Err(ParseError(msg.into()))
}

/// A finite number, or an error naming the word and what it should be.
fn number(word: Option<&str>, what: &str) -> Result<f64, ParseError> {
    let Some(w) = word else {
        return err(format!("missing {what}"));
    };
    match w.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => err(format!("{what} `{w}` is not a finite number")),
        Err(_) => err(format!("{what} `{w}` is not a number")),
    }
}

fn vec3(words: &mut std::str::SplitAsciiWhitespace<'_>, what: &str) -> Result<Vec3, ParseError> {
    let mut v = [0.0f32; 3];
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let x = number(words.next(), &format!("{what} {axis}"))?;
        if x.abs() > f32::MAX as f64 {
            return err(format!("{what} {axis} = {x} is too large"));
        }
        v[k] = x as f32;
    }
    Ok(Vec3::from(v))
}

/// A set name: letters, digits, `_`, `-` (as a scene block's), at most 64 characters.
pub fn check_name(name: &str) -> Result<(), ParseError> {
    if name.is_empty()
        || name.len() > 64
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return err(format!(
            "set name `{name}` must be 1 to 64 letters, digits, `_` or `-`"
        ));
    }
    Ok(())
}

fn name(word: Option<&str>, what: &str) -> Result<String, ParseError> {
    let Some(w) = word else {
        return err(format!("missing {what}"));
    };
    check_name(w)?;
    Ok(w.to_string())
}

fn end(words: &mut std::str::SplitAsciiWhitespace<'_>, cmd: &str) -> Result<(), ParseError> {
    match words.next() {
        None => Ok(()),
        Some(w) => err(format!("unexpected `{w}` after the `{cmd}` command")),
    }
}

impl Command {
    /// Parse one line. Leading and trailing blanks are ignored; words are case-sensitive.
    pub fn parse(line: &str) -> Result<Command, ParseError> {
        let mut words = line.split_ascii_whitespace();
        let Some(verb) = words.next() else {
            return err("empty command (`help` lists them)");
        };
        let cmd = match verb {
            "force" => {
                let set = name(words.next(), "set name")?;
                let newton = match words.clone().next() {
                    Some("accel") => {
                        words.next();
                        false
                    }
                    Some("newton") => {
                        words.next();
                        true
                    }
                    _ => false,
                };
                let v = vec3(&mut words, if newton { "force" } else { "acceleration" })?;
                let until = match words.next() {
                    None => Until::Stopped,
                    Some("for") => {
                        let d = number(words.next(), "duration")?;
                        if !(d > 0.0 && d <= MAX_DURATION) {
                            return err(format!(
                                "duration {d} s must lie in (0, {MAX_DURATION}] s"
                            ));
                        }
                        Until::For(d)
                    }
                    Some(x) => return err(format!("expected `for SECONDS` or the end, got `{x}`")),
                };
                end(&mut words, "force")?;
                let push = if newton {
                    Push::Newton(v)
                } else {
                    if v.length() > MAX_ACCEL {
                        return err(format!(
                            "acceleration {:?} m/s² exceeds {MAX_ACCEL} m/s²",
                            v.to_array()
                        ));
                    }
                    Push::Accel(v)
                };
                return Ok(Command::Force { set, push, until });
            }
            "stop" => Command::Stop {
                set: match words.next() {
                    None => None,
                    Some(w) => Some(name(Some(w), "set name")?),
                },
            },
            "pause" => Command::Pause,
            "resume" => Command::Resume,
            "step" => match words.next() {
                None => Command::Step(1),
                Some("--stages") => Command::StepStages,
                Some(w) => match w.parse::<u64>() {
                    Ok(n) if (1..=MAX_STEPS).contains(&n) => Command::Step(n),
                    _ => {
                        return err(format!(
                            "step count `{w}` must be a whole number in [1, {MAX_STEPS}]"
                        ))
                    }
                },
            },
            "set" => {
                let param = words
                    .next()
                    .ok_or_else(|| ParseError("missing parameter name (`list` shows them)".into()))?
                    .to_string();
                let value = number(words.next(), &format!("value of `{param}`"))?;
                Command::Set {
                    param,
                    value: value as f32,
                }
            }
            "select" => {
                let name = name(words.next(), "name of the new set")?;
                let region = match words.next() {
                    Some("box") => {
                        let lo = vec3(&mut words, "box corner 1")?;
                        let hi = vec3(&mut words, "box corner 2")?;
                        Region::Box(Aabb::new(lo.min(hi), lo.max(hi)))
                    }
                    Some("sphere") => {
                        let center = vec3(&mut words, "sphere centre")?;
                        let radius = number(words.next(), "sphere radius")?;
                        if !(radius > 0.0 && radius < f32::MAX as f64) {
                            return err(format!("sphere radius {radius} m must be positive"));
                        }
                        Region::Sphere {
                            center,
                            radius: radius as f32,
                        }
                    }
                    Some(x) => return err(format!("expected `box` or `sphere`, got `{x}`")),
                    None => return err("missing `box` or `sphere`"),
                };
                Command::Select { name, region }
            }
            "list" => Command::List,
            "checkpoint" => Command::Checkpoint,
            "quit" => Command::Quit,
            "help" => Command::Help,
            other => return err(format!("unknown command `{other}` (`help` lists them)")),
        };
        end(&mut words, verb)?;
        Ok(cmd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_parse_with_their_defaults() {
        let f = Command::parse("  force cube_a 0 30 0 for 0.8 ").unwrap();
        assert_eq!(
            f,
            Command::Force {
                set: "cube_a".into(),
                push: Push::Accel(Vec3::new(0.0, 30.0, 0.0)),
                until: Until::For(0.8),
            }
        );
        assert!(matches!(
            Command::parse("force a newton 1 2 3").unwrap(),
            Command::Force {
                push: Push::Newton(_),
                until: Until::Stopped,
                ..
            }
        ));
        assert_eq!(Command::parse("step").unwrap(), Command::Step(1));
        assert_eq!(Command::parse("stop").unwrap(), Command::Stop { set: None });
        let Command::Select { region, .. } = Command::parse("select s box 1 0 1 0 1 0").unwrap()
        else {
            panic!("a selection")
        };
        assert!(region.contains(Vec3::splat(0.5)), "corners in any order");
    }

    #[test]
    fn malformed_lines_name_the_problem() {
        for (line, needle) in [
            ("force a 0 nan 0", "not a finite number"),
            ("force a 0 x 0", "not a number"),
            ("force a 0 1", "missing acceleration z"),
            ("force a 0 1 0 until 3", "expected `for SECONDS`"),
            ("force a 0 1 0 for 0", "duration"),
            ("force a 0 2000 0", "exceeds"),
            ("force a/b 0 1 0", "set name"),
            ("step 0", "step count"),
            ("pause now", "unexpected `now`"),
            ("select s cube 0 0 0 1", "expected `box` or `sphere`"),
            ("select s sphere 0 0 0 -1", "radius"),
            ("jump", "unknown command"),
            ("", "empty command"),
        ] {
            let e = Command::parse(line).expect_err(line);
            assert!(e.0.contains(needle), "`{line}`: {e}");
        }
    }
}
