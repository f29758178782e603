//! `step --stages`: one step of a paused run, stage by stage. Observers get the particles after
//! every stage of the assembled step, in its order, and the last of them is the frame that
//! follows the step, to the bit; a run that asks for none gets none.

mod common;

use std::thread;

use macsph_solver::control::{self, Source};
use macsph_solver::observe::{Frame, Observer, StageFrame};
use macsph_solver::run::{run_controlled, RunOptions};
use macsph_solver::world::World;

#[derive(Default)]
struct Watch {
    stages: Vec<StageFrame>,
    frames: Vec<Frame>,
}

impl Observer for Watch {
    fn wants_frames(&self) -> bool {
        true
    }
    fn wants_velocities(&self) -> bool {
        true
    }
    fn wants_stages(&self) -> bool {
        true
    }
    fn frame(&mut self, frame: &Frame) -> anyhow::Result<()> {
        self.frames.push(frame.clone());
        Ok(())
    }
    fn stage(&mut self, stage: &StageFrame) -> anyhow::Result<()> {
        self.stages.push(stage.clone());
        Ok(())
    }
}

/// The coarse thin-band cubes (mixed: the longest step), paused, driven by `lines`, ending
/// after `steps` steps (once the lines are sent the control source closes and the run goes on).
fn paused_run(lines: &[&str], steps: u64) -> (World, Watch, Vec<String>) {
    let mut w = common::coarse_world("cubes_thin.toml", "mixed", |t| {
        t.replacen("thickness = 0.04", "thickness = 0.08", 1)
    });
    let (remote, inbox) = control::channel();
    let mut c = control::Controller::new(Some(inbox));
    c.set_paused(true);
    let h = thread::spawn(move || {
        let mut watch = Watch::default();
        let opts = RunOptions {
            steps: Some(steps),
            ..RunOptions::default()
        };
        run_controlled(&mut w, c, &mut [&mut watch], &opts).unwrap_or_else(|e| panic!("{e}"));
        (w, watch)
    });
    let replies = (lines.iter())
        .map(|l| remote.submit(l, Source::Console))
        .collect();
    drop(remote);
    let (w, watch) = h.join().unwrap();
    (w, watch, replies)
}

fn bits(f: &Frame) -> Vec<u32> {
    let mut b: Vec<u32> = f.positions.iter().flatten().map(|x| x.to_bits()).collect();
    b.extend(f.velocities.iter().flatten().map(|x| x.to_bits()));
    b.extend(f.densities.iter().map(|x| x.to_bits()));
    b.extend(f.pressures.iter().map(|x| x.to_bits()));
    b.extend(f.classes.iter().map(|&c| c as u32));
    b.extend(f.ids.iter().copied());
    b
}

#[test]
fn step_stages_gives_every_stage_of_the_step_in_order_and_ends_on_the_next_frame() {
    let (w, watch, replies) = paused_run(&["step --stages"], 1);
    assert!(
        replies[0].starts_with("ok step 1 stage by stage"),
        "{replies:?}"
    );
    assert_eq!(w.step_count(), 1);
    let names: Vec<&str> = watch.stages.iter().map(|s| s.name).collect();
    let planned: Vec<&str> = w.stages().iter().map(|s| s.name()).collect();
    assert_eq!(names, planned, "one entry per stage, in the step's order");
    assert!(
        names.len() > 15,
        "a mixed step has its many stages: {names:?}"
    );
    for (k, s) in watch.stages.iter().enumerate() {
        assert_eq!(s.index, k);
        assert_eq!((s.frame.step, s.frame.time), (0, 0.0), "the step's start");
    }
    // The first frame is the start; the second follows the step.
    assert_eq!(
        watch.frames.len(),
        2,
        "the staged step is followed by a frame"
    );
    let next = &watch.frames[1];
    assert_eq!(next.step, 1);
    let last = &watch.stages.last().unwrap().frame;
    assert!(
        bits(last) == bits(next),
        "the last stage is the next frame, to the bit"
    );
    // An early stage differs from the end: the stages show the step in the making.
    assert!(bits(&watch.stages[0].frame) != bits(next));
}

#[test]
fn plain_steps_hand_no_stage_to_observers() {
    let (w, watch, _) = paused_run(&["step 3"], 3);
    assert_eq!(w.step_count(), 3);
    assert!(watch.stages.is_empty());
}

#[test]
fn every_stage_says_which_fields_it_writes() {
    let (_, watch, _) = paused_run(&["step --stages"], 1);
    let writes = |name: &str| {
        (watch.stages.iter().find(|s| s.name == name))
            .unwrap_or_else(|| panic!("no stage {name}"))
            .changed
    };
    assert_eq!(writes("pressure"), ["pressure"]);
    assert_eq!(writes("classify"), ["class"]);
    assert!(writes("integrate").contains(&"velocity"));
    assert!(writes("sph_forces").contains(&"acceleration"));
}
