//! The study's error measures on synthetic inputs with known answers.

use std::path::Path;

use macsph::study::plot::{pareto_front, render, tick_label, Chart, Line};
use macsph_solver::validation::errors::{
    against_table, centreline_error, hydrostatic_error, interpolate, max_difference,
    rms_difference, rms_relative, Layer,
};
use macsph_solver::validation::reference::{Ghia, Table};

/// A front series that passes through every tabulated point, sampled densely in between.
fn dense_series(table: &[(f64, f64)], f: impl Fn(f64, f64) -> f64) -> Vec<(f64, f64)> {
    let mut s = Vec::new();
    for w in table.windows(2) {
        for k in 0..10 {
            let t = w[0].0 + (w[1].0 - w[0].0) * k as f64 / 10.0;
            let z = w[0].1 + (w[1].1 - w[0].1) * k as f64 / 10.0;
            s.push((t, f(t, z)));
        }
    }
    let last = *table.last().unwrap();
    s.push((last.0, f(last.0, last.1)));
    s
}

const FRONT: [(f64, f64); 5] = [
    (0.41, 1.11),
    (0.84, 1.22),
    (1.19, 1.44),
    (1.43, 1.67),
    (1.63, 1.89),
];

#[test]
fn a_front_that_matches_the_table_has_zero_error() {
    let series = dense_series(&FRONT, |_, z| z);
    let pairs = against_table(&series, &FRONT);
    assert_eq!(pairs.len(), FRONT.len());
    assert!(rms_relative(&pairs) < 1e-12, "{}", rms_relative(&pairs));
    assert!(rms_difference(&pairs) < 1e-12);
}

#[test]
fn a_shifted_front_gives_the_shift() {
    // Z + d: the RMS and max differences are d.
    let d = 0.07;
    let pairs = against_table(&dense_series(&FRONT, |_, z| z + d), &FRONT);
    assert!((rms_difference(&pairs) - d).abs() < 1e-12);
    assert!((max_difference(&pairs) - d).abs() < 1e-12);
    // Z·(1 + e): the RMS relative error is e.
    let e = 0.05;
    let pairs = against_table(&dense_series(&FRONT, |_, z| z * (1.0 + e)), &FRONT);
    assert!((rms_relative(&pairs) - e).abs() < 1e-12);
}

#[test]
fn table_points_outside_the_series_are_not_compared() {
    let series = [(0.5, 1.0), (1.0, 2.0)];
    assert_eq!(interpolate(&series, 0.75), Some(1.5));
    assert_eq!(interpolate(&series, 0.5), Some(1.0));
    assert_eq!(interpolate(&series, 0.4), None);
    assert_eq!(interpolate(&series, 1.1), None);
    let pairs = against_table(&series, &[(0.2, 9.0), (0.75, 1.5), (2.0, 9.0)]);
    assert_eq!(pairs, vec![(1.5, 1.5)]);
    assert!(rms_relative(&[]).is_nan());
}

fn layers(f: impl Fn(f64) -> f64) -> Vec<Layer> {
    (1..=20)
        .map(|k| {
            let depth = 0.01 * k as f64;
            Layer {
                depth,
                pressure: f(depth),
                count: 100,
            }
        })
        .collect()
}

#[test]
fn a_hydrostatic_profile_has_zero_error_and_a_scaled_one_its_scale() {
    let rho_g = 1000.0 * 9.81;
    let (l2, max) = hydrostatic_error(&layers(|d| rho_g * d), rho_g, 0.0);
    assert!(l2 < 1e-12 && max < 1e-12, "{l2} {max}");
    let (l2, max) = hydrostatic_error(&layers(|d| 1.02 * rho_g * d), rho_g, 0.0);
    assert!(
        (l2 - 0.02).abs() < 1e-12 && (max - 0.02).abs() < 1e-12,
        "{l2} {max}"
    );
    // One layer 10 % off among 20: the max sees it, the L2 norm weighs it by its depth.
    let (l2, max) = hydrostatic_error(
        &layers(|d| {
            if d > 0.195 {
                1.1 * rho_g * d
            } else {
                rho_g * d
            }
        }),
        rho_g,
        0.0,
    );
    assert!((max - 0.1).abs() < 1e-9, "{max}");
    let squares: f64 = (1..=20).map(|k| (k * k) as f64).sum();
    assert!((l2 - 0.1 * 20.0 / squares.sqrt()).abs() < 1e-9, "{l2}");
    // Layers shallower than the limit are left out.
    let (_, max) = hydrostatic_error(
        &layers(|d| {
            if d < 0.055 {
                2.0 * rho_g * d
            } else {
                rho_g * d
            }
        }),
        rho_g,
        0.055,
    );
    assert!(max < 1e-12);
    assert!(hydrostatic_error(&layers(|d| d), rho_g, 1.0).0.is_nan());
}

#[test]
fn centreline_error_is_the_velocity_offset_in_lid_units() {
    let ghia = Ghia {
        u: vec![(0.0, 0.0), (0.5, -0.2), (1.0, 1.0)],
        v: vec![(0.0, 0.0), (0.25, 0.17), (1.0, 0.0)],
    };
    let u_of = |y: f64| ghia.u.iter().find(|p| p.0 == y).unwrap().1;
    let v_of = |x: f64| ghia.v.iter().find(|p| p.0 == x).unwrap().1;
    // A lid of 2 m/s and velocities twice the reference: no error in lid units.
    let e = centreline_error(&ghia, |y| 2.0 * u_of(y), |x| 2.0 * v_of(x), 2.0);
    assert!(e.max < 1e-12 && e.rms < 1e-12, "{e:?}");
    // v off by 0.03 of the lid speed everywhere, u exact: max 0.03, RMS 0.03·sqrt(3/6).
    let e = centreline_error(&ghia, u_of, |x| v_of(x) + 0.03, 1.0);
    assert!((e.max - 0.03).abs() < 1e-12, "{e:?}");
    assert!((e.rms - 0.03 * 0.5f64.sqrt()).abs() < 1e-12, "{e:?}");
}

#[test]
fn reference_tables_name_the_file_and_line_of_a_bad_value() {
    let t = Table::parse(
        Path::new("ref.csv"),
        "# comment\nT,Z\n0.41,1.11\n\n0.84,1.22\n",
    )
    .expect("valid table");
    assert_eq!(t.header, ["T", "Z"]);
    assert_eq!(t.pairs("T", "Z").unwrap(), vec![(0.41, 1.11), (0.84, 1.22)]);
    let e = t.pairs("T", "H").unwrap_err().to_string();
    assert!(e.contains("\"H\""), "{e}");
    let e = Table::parse(Path::new("ref.csv"), "T,Z\n0.41,1.11\n0.84,x\n")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("ref.csv:3:"), "{e}");
    let e = Table::parse(Path::new("ref.csv"), "T,Z\n0.41\n")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("ref.csv:2:") && e.contains("1 values"), "{e}");
}

#[test]
fn the_pareto_front_keeps_only_runs_nothing_beats() {
    let pts = [
        (1.0, 0.5),
        (2.0, 0.6),
        (2.0, 0.2),
        (3.0, 0.3),
        (4.0, 0.1),
        (0.5, 0.9),
    ];
    assert_eq!(
        pareto_front(&pts),
        vec![(0.5, 0.9), (1.0, 0.5), (2.0, 0.2), (4.0, 0.1)]
    );
}

#[test]
fn axis_labels_are_short() {
    assert_eq!(tick_label(0.05), "0.05");
    assert_eq!(tick_label(20.0), "20");
    assert_eq!(tick_label(1e-5), "1E-5");
    assert_eq!(tick_label(2e-6), "2E-6");
}

#[test]
fn a_chart_draws_its_lines_in_their_colours() {
    let chart = Chart {
        title: "t".into(),
        x_label: "wall time (s)".into(),
        y_label: "error".into(),
        lines: vec![
            Line {
                label: "spacing".into(),
                points: vec![(1.0, 0.1), (10.0, 0.01)],
            },
            Line {
                label: "cfl".into(),
                points: vec![(2.0, 0.1), (f64::NAN, 0.05), (3.0, 0.0)],
            },
        ],
    };
    let c = render(&chart, 400, 300);
    let count = |rgb: [u8; 3]| c.pixels.iter().filter(|p| **p == rgb).count();
    let palette = macsph::study::plot::PALETTE;
    assert!(count(palette[0]) > 100, "the first line is drawn");
    assert!(
        count(palette[1]) > 20,
        "the second line's one valid point and legend"
    );
    let png = c.to_png().expect("encodes");
    assert_eq!(&png[1..4], b"PNG");
}

/// A run of `study` with `knob = value` that measured `errors`; it costs `1/value` seconds.
fn record(
    study: &str,
    knob: &str,
    value: f64,
    errors: &[(&'static str, f64)],
) -> macsph::study::RunRecord {
    macsph::study::RunRecord {
        study: study.into(),
        knob: knob.into(),
        value: format!("{value}"),
        settings: Vec::new(),
        outcome: Ok(macsph_solver::validation::measure::Measured {
            errors: errors.to_vec(),
            wall_seconds: 1.0 / value,
            cpu_seconds: 1.0 / value,
            sim_seconds: 1.0,
            steps: 10,
            particles: 100,
        }),
    }
}

#[test]
fn errors_that_fall_as_the_square_of_the_spacing_have_order_two() {
    use macsph::study::report::{markdown, orders, StudyResult};
    let run = |knob: &str, value: f64, e: f64| {
        record(
            "hydrostatic",
            knob,
            value,
            &[("pressure_l2", e), ("energy_change", -e)],
        )
    };
    let study = macsph::study::plan::studies(true)
        .into_iter()
        .find(|s| s.name == "hydrostatic")
        .expect("a hydrostatic study");
    let result = StudyResult {
        study,
        records: vec![
            run("spacing", 0.01, 3e-4),
            run("spacing", 0.02, 1.2e-3),
            run("spacing", 0.005, 3e-4 / 2f64.powf(1.5)),
            run("cfl", 0.25, 1e-3),
            run("cfl", 0.5, 2e-3),
        ],
    };
    let found = orders(&result);
    let l2: Vec<_> = found
        .iter()
        .filter(|o| o.measure == "pressure_l2")
        .collect();
    assert_eq!(l2.len(), 2, "{found:?}");
    assert_eq!(
        (l2[0].coarse.as_str(), l2[0].fine.as_str()),
        ("0.02", "0.01")
    );
    assert!((l2[0].order - 2.0).abs() < 1e-9, "{found:?}");
    assert!((l2[1].order - 1.5).abs() < 1e-9, "{found:?}");
    // A signed measure converges by its magnitude; a knob that is not a resolution has no order.
    assert!(found
        .iter()
        .any(|o| o.measure == "energy_change" && (o.order - 2.0).abs() < 1e-9));
    assert!(found.iter().all(|o| o.knob == "spacing"), "{found:?}");
    assert!(markdown(&[result], "").contains("| spacing | 0.02 | 0.01 | 2.00 | 2.00 |"));
}

#[test]
fn richardson_finds_the_order_and_the_limit_of_an_error_that_changes_sign() {
    use macsph::study::report::{extrapolations, markdown, StudyResult};
    use macsph::study::RunRecord;
    // e(Δ) = −0.006 + 30·Δ²: +0.6 % at 0.02, −0.3 % at 0.01, −0.525 % at 0.005.
    let e = |d: f64| -0.006 + 30.0 * d * d;
    let run = |knob: &str, value: f64, e: f64| {
        record("standing_wave", knob, value, &[("period_shift", e)])
    };
    let study = macsph::study::plan::studies(true)
        .into_iter()
        .find(|s| s.name == "standing_wave")
        .expect("a standing-wave study");
    let mut records: Vec<RunRecord> = [0.01, 0.005, 0.02]
        .iter()
        .map(|&d| run("spacing", d, e(d)))
        .collect();
    // Not refined by one ratio: no extrapolation from these.
    records.extend([
        run("cells", 10.0, 0.1),
        run("cells", 20.0, 0.05),
        run("cells", 30.0, 0.04),
    ]);
    let result = StudyResult { study, records };
    let found = extrapolations(&result);
    assert_eq!(found.len(), 1, "{found:?}");
    let x = &found[0];
    assert_eq!(x.values, ["0.02", "0.01", "0.005"].map(String::from));
    assert!((x.order - 2.0).abs() < 1e-9, "{x:?}");
    assert!((x.limit + 0.006).abs() < 1e-12, "{x:?}");
    assert!(markdown(&[result], "")
        .contains("| spacing | 0.02, 0.01, 0.005 | period_shift | 2.00 | -0.00600 |"));
}
