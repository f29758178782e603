//! End to end through the command line: `macsph run SCENE --save FILE.rrd` records points whose
//! `id` follows the particle across the storage re-sorts (`reorder_every`), with finite density
//! and pressure on each.

use std::collections::HashMap;
use std::process::Command;

use macsph::stream::{decode_rrd, layout, RowSummary};

mod common;

const REORDER_EVERY: i64 = 4;
const SPACING: f32 = 0.02;

#[test]
fn a_saved_run_keeps_each_particle_id_across_reorders() {
    let text = std::fs::read_to_string(common::repo("scenes/cubes_coarse.toml")).unwrap();
    // Frames every 5 ms, a re-sort every 4 steps: every pair of frames straddles re-sorts.
    let text = text
        .replacen(
            "spacing = 0.02\n",
            &format!("spacing = 0.02\nreorder_every = {REORDER_EVERY}\n"),
            1,
        )
        .replacen("fps = 25", "fps = 200", 1);
    assert!(text.contains("reorder_every = 4") && text.contains("fps = 200"));
    let dir = std::env::temp_dir().join(format!("macsph-cli-ids-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("cubes_reorder.toml");
    let rrd = dir.join("x.rrd");
    std::fs::write(&scene, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_macsph"))
        .arg("run")
        .arg(&scene)
        .args(["--until", "0.06", "--quiet", "--save"])
        .arg(&rrd)
        .output()
        .expect("runs macsph");
    assert!(
        out.status.success(),
        "macsph run failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = decode_rrd(&rrd).unwrap();
    let _ = std::fs::remove_dir_all(&dir);

    let steps = s.entity("metrics/dt").expect("metrics/dt").times["step"]
        .iter()
        .copied()
        .max()
        .unwrap();
    assert!(
        steps >= 3 * REORDER_EVERY,
        "{steps} steps: too few to pass a re-sort"
    );

    let sph = s
        .entity(&layout::class_path(
            macsph_solver::particles::ParticleClass::Sph,
        ))
        .unwrap();
    let mut frames: Vec<&RowSummary> = sph.rows.iter().filter(|r| !r.is_static).collect();
    frames.sort_by_key(|r| r.times["step"]);
    assert!(frames.len() >= 8, "{} frames", frames.len());
    let n = frames[0].positions.len();
    assert_eq!(n, 2880, "the scene's particle count");

    let mut reordered = 0;
    for w in frames.windows(2) {
        let (a, b) = (w[0], w[1]);
        for r in [a, b] {
            let (ids, rho, p) = (
                &r.numbers["id"],
                &r.numbers["density"],
                &r.numbers["pressure"],
            );
            assert!(ids.len() == n && rho.len() == n && p.len() == n && r.positions.len() == n);
            assert!(
                rho.iter()
                    .all(|x| x.is_finite() && (900.0..1100.0).contains(x)),
                "step {}: a density out of range",
                r.times["step"]
            );
            assert!(p.iter().all(|x| x.is_finite()), "step {}", r.times["step"]);
        }
        if a.numbers["id"] != b.numbers["id"] {
            reordered += 1;
        }
        // Each id moves no further than the fastest particle could in the time between the
        // frames (plus a tenth of the spacing); a point that changed particle jumps at least
        // about a spacing.
        let dt = (b.times["sim_time"] - a.times["sim_time"]) as f32 * 1e-9;
        let vmax = a.numbers["speed"]
            .iter()
            .chain(&b.numbers["speed"])
            .fold(0.0f64, |m, &v| m.max(v)) as f32;
        let reach = 1.5 * vmax * dt + 0.1 * SPACING;
        let at: HashMap<u64, [f32; 3]> = a.numbers["id"]
            .iter()
            .zip(&a.positions)
            .map(|(&id, &x)| (id as u64, x))
            .collect();
        assert_eq!(at.len(), n, "ids repeat in a frame");
        for (&id, x) in b.numbers["id"].iter().zip(&b.positions) {
            let x0 = at
                .get(&(id as u64))
                .unwrap_or_else(|| panic!("id {id} is new at step {}", b.times["step"]));
            let d = (0..3).map(|c| (x[c] - x0[c]).powi(2)).sum::<f32>().sqrt();
            assert!(
                d <= reach,
                "particle {id} moved {d:.4} m from step {} to {} (at most {reach:.4} m at \
                 {vmax:.3} m/s)",
                a.times["step"],
                b.times["step"]
            );
        }
    }
    assert!(
        reordered > 0,
        "the storage order never changed between two frames: nothing was tested"
    );
}
