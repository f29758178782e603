//! Per-point data in the recording (on by default): every point carries the particle's stable
//! id, which follows the particle when the storage is re-sorted, and its density and pressure.

use std::collections::HashMap;

use macsph::stream::{self, decode_rrd, layout, StreamArgs};
use macsph_solver::particles::ParticleClass;
use macsph_solver::run;

mod common;

#[test]
fn points_carry_stable_ids_density_pressure_and_sets() {
    let path = common::repo("scenes/cubes_coarse.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    // Re-sort the storage every 2 steps, so that frames 2 steps apart straddle a reorder.
    let text = text.replacen("spacing = 0.02\n", "spacing = 0.02\nreorder_every = 2\n", 1);
    assert!(text.contains("reorder_every = 2"));
    let mut world = common::world_from(&text);

    let rrd = std::env::temp_dir().join(format!("macsph-point-details-{}.rrd", std::process::id()));
    let args = StreamArgs {
        save: Some(rrd.clone()),
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().expect("an observer");
    obs.begin(&run::run_info(&world)).unwrap();
    let mut frames = Vec::new();
    for k in 0..3 {
        if k > 0 {
            for _ in 0..3 {
                world.step().unwrap_or_else(|e| panic!("{e}"));
            }
        }
        let f = run::frame(&world, obs.wants_velocities());
        obs.frame(&f).unwrap();
        frames.push(f);
    }
    obs.finish().unwrap();
    // The test is only worth something if the storage order did change.
    assert!(
        frames.windows(2).any(|w| w[0].ids != w[1].ids),
        "no reorder between the frames"
    );

    let s = decode_rrd(&rrd).unwrap();
    let _ = std::fs::remove_file(&rrd);
    let sph = s.entity("fluid/sph").expect("fluid/sph");
    let rows: Vec<_> = sph.rows.iter().filter(|r| !r.is_static).collect();
    assert_eq!(rows.len(), frames.len());
    let mut last: Option<HashMap<u32, [f32; 3]>> = None;
    for (row, f) in rows.iter().zip(&frames) {
        let n = row.positions.len();
        assert!(n > 1000, "{n} SPH points");
        let ids = &row.numbers["id"];
        let (rho, p) = (&row.numbers["density"], &row.numbers["pressure"]);
        let sets = &row.strings["sets"];
        assert!(ids.len() == n && rho.len() == n && p.len() == n && sets.len() == n);
        // Each point's values are its particle's, found by id.
        let of_id: HashMap<u32, usize> = f.ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
        let mut by_id = HashMap::new();
        for k in 0..n {
            let id = ids[k] as u32;
            let i = of_id[&id];
            assert_eq!(f.classes[i], ParticleClass::Sph);
            assert_eq!(row.positions[k], f.positions[i], "id {id}");
            assert_eq!(rho[k], f.densities[i] as f64, "id {id}");
            assert_eq!(p[k], f.pressures[i] as f64, "id {id}");
            assert!(
                rho[k] > 900.0 && rho[k] < 1100.0,
                "id {id}: density {}",
                rho[k]
            );
            let expect = world_sets(world.sets(), f.set_bits[i]);
            assert_eq!(sets[k], expect, "id {id}");
            by_id.insert(id, row.positions[k]);
        }
        assert_eq!(by_id.len(), n, "ids repeat within a frame");
        // An id follows its particle: from frame to frame it moves a little, never the jump of
        // a re-sorted storage position.
        if let Some(prev) = &last {
            for (id, x) in &by_id {
                let x0 = prev[id];
                let d = ((x[0] - x0[0]).powi(2) + (x[1] - x0[1]).powi(2) + (x[2] - x0[2]).powi(2))
                    .sqrt();
                assert!(
                    d < 0.002,
                    "particle {id} moved {d} m between two frames 3 steps apart"
                );
            }
        }
        last = Some(by_id);
    }
    // The cubes are sets of the pool's own particles: their points name both.
    let sets = &rows[0].strings["sets"];
    for name in ["pool", "pool, cube_a", "pool, cube_b"] {
        assert!(sets.iter().any(|s| s == name), "no point in sets `{name}`");
    }
    // MAC markers carry no density or pressure of their own; there are none in an SPH run.
    assert!(s
        .entity(&layout::class_path(ParticleClass::Mac).to_string())
        .is_none_or(|e| { !e.temporal_components.contains("density") }));
}

fn world_sets(names: &[String], mask: u64) -> String {
    (0..names.len())
        .filter(|&b| mask & (1u64 << b) != 0)
        .map(|b| names[b].as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// `--point-details off` leaves the points bare.
#[test]
fn point_details_off_leaves_only_positions() {
    let rrd = std::env::temp_dir().join(format!("macsph-no-details-{}.rrd", std::process::id()));
    let args = StreamArgs {
        save: Some(rrd.clone()),
        point_details: stream::Switch::Off,
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().unwrap();
    obs.begin(&stream::testing::run_info()).unwrap();
    obs.frame(&stream::testing::frame(0, 500)).unwrap();
    obs.finish().unwrap();
    let s = decode_rrd(&rrd).unwrap();
    let _ = std::fs::remove_file(&rrd);
    let sph = s.entity("fluid/sph").unwrap();
    for c in ["id", "density", "pressure", "sets", "speed"] {
        assert!(!sph.temporal_components.contains(c), "{c}: {sph:?}");
    }
}

/// `--color-by density` and `--color-by pressure` map each particle through a fixed scale
/// (density error 0–2 %, pressure 0–`ρ0·g·H`): a particle keeps its colour when another one
/// spikes, and MAC markers keep their class colour.
#[test]
fn density_and_pressure_colours_use_a_fixed_scale() {
    use macsph::stream::testing;
    use macsph::stream::{ColorBy, Switch};
    let info = testing::run_info();
    for by in [ColorBy::Density, ColorBy::Pressure] {
        let rrd =
            std::env::temp_dir().join(format!("macsph-colour-{by:?}-{}.rrd", std::process::id()));
        let args = StreamArgs {
            save: Some(rrd.clone()),
            color_by: by,
            arrows: Switch::Off,
            ..StreamArgs::default()
        };
        let mut obs = stream::open(&args).unwrap().unwrap();
        obs.begin(&info).unwrap();
        let mut f0 = testing::frame(0, 600);
        for (i, p) in f0.pressures.iter_mut().enumerate() {
            *p = info.pressure_scale * (i % 5) as f32 / 4.0;
        }
        // The same particles a step later, one SPH particle spiking.
        let spike = f0
            .classes
            .iter()
            .position(|c| *c == ParticleClass::Sph)
            .unwrap();
        let mut f1 = f0.clone();
        f1.step += 1;
        f1.time += 0.04;
        f1.densities[spike] = 3000.0;
        f1.pressures[spike] = 1e7;
        obs.frame(&f0).unwrap();
        obs.frame(&f1).unwrap();
        obs.finish().unwrap();
        let s = decode_rrd(&rrd).unwrap();
        let _ = std::fs::remove_file(&rrd);

        let sph = s.entity("fluid/sph").unwrap();
        let rows: Vec<_> = sph.rows.iter().filter(|r| !r.is_static).collect();
        assert_eq!(rows.len(), 2);
        let (c0, c1) = (&rows[0].colors, &rows[1].colors);
        assert_eq!(
            c0.len(),
            rows[0].positions.len(),
            "{by:?}: a colour a point"
        );
        let sph_idx: Vec<usize> = (0..f0.classes.len())
            .filter(|&i| f0.classes[i] == ParticleClass::Sph)
            .collect();
        let k_spike = sph_idx.iter().position(|&i| i == spike).unwrap();
        let yellow = layout::pack_color(layout::viridis(1.0));
        assert_eq!(c1[k_spike], yellow, "{by:?}: the spike is at the top");
        for (k, &i) in sph_idx.iter().enumerate() {
            let t = match by {
                ColorBy::Density => (f0.densities[i] / info.rest_density - 1.0).abs() / 0.02,
                _ => f0.pressures[i] / info.pressure_scale,
            };
            let expect = layout::pack_color(layout::viridis(t));
            assert_eq!(c0[k], expect, "{by:?}: particle {i}, t = {t}");
            if k != k_spike {
                assert_eq!(c1[k], c0[k], "{by:?}: particle {i} changed colour");
            }
        }
        // The colours span the scale: not all one shade.
        let distinct: std::collections::BTreeSet<u32> = c0.iter().copied().collect();
        assert!(distinct.len() >= 3, "{by:?}: {} colours", distinct.len());
        let mac = s.entity("fluid/mac").unwrap();
        assert!(
            !mac.temporal_components.contains("Points3D:colors"),
            "{by:?}: MAC markers were recoloured"
        );
    }
}
