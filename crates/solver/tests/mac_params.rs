//! The `[mac]` table of a scene file: parsing, defaults and clear errors.

use macsph_solver::mac::{MacParams, PoissonSolver, WallKind};
use serde::Deserialize;

#[derive(Deserialize, Debug)]
struct Scene {
    mac: MacParams,
}

fn parse(text: &str) -> Result<MacParams, String> {
    let scene: Scene = toml::from_str(text).map_err(|e| e.to_string())?;
    scene.mac.validate().map_err(|e| e.to_string())?;
    Ok(scene.mac)
}

#[test]
fn full_table_parses() {
    let p = parse(
        r#"
        [mac]
        cell_size = 0.03125
        gamma = 0.9
        poisson = "sor"
        tolerance = 1e-8
        sor_omega = 1.9
        max_iterations = 500
        wall = "free_slip"
        lid_velocity = [1.0, 0.0, 0.0]
        cfl = 0.4
        [mac.walls]
        y_max = "no_slip"
        "#,
    )
    .unwrap();
    assert_eq!(p.cell_size, Some(0.03125));
    assert_eq!(p.gamma, Some(0.9));
    assert_eq!(p.poisson, PoissonSolver::Sor);
    assert_eq!(p.tolerance, 1e-8);
    assert_eq!(p.sor_omega, 1.9);
    assert_eq!(p.max_iterations, 500);
    assert_eq!(p.wall, Some(WallKind::FreeSlip));
    assert_eq!(p.wall_kind(1, 1), WallKind::NoSlip);
    assert_eq!(p.wall_kind(0, 0), WallKind::FreeSlip);
    assert_eq!(p.lid_velocity, [1.0, 0.0, 0.0]);
    assert_eq!(p.cfl, 0.4);
}

#[test]
fn solver_names_are_lower_case() {
    for (name, solver) in [
        ("sor", PoissonSolver::Sor),
        ("pcg", PoissonSolver::Pcg),
        ("mgpcg", PoissonSolver::Mgpcg),
    ] {
        let p = parse(&format!("[mac]\npoisson = \"{name}\"\n")).unwrap();
        assert_eq!(p.poisson, solver);
    }
    assert!(parse("[mac]\npoisson = \"SOR\"\n").is_err());
}

#[test]
fn empty_table_gives_defaults() {
    let p = parse("[mac]\n").unwrap();
    assert_eq!(p, MacParams::default());
    assert_eq!(p.poisson, PoissonSolver::Mgpcg);
    assert_eq!(p.tolerance, 1e-6);
    assert_eq!(p.sor_omega, 1.7);
    assert_eq!(p.cfl, 0.5);
    assert_eq!(p.gamma, None);
}

fn assert_refused(text: &str, needles: &[&str]) {
    let e = parse(text).expect_err("malformed [mac] table accepted");
    for n in needles {
        assert!(e.contains(n), "error {e:?} does not mention {n:?}");
    }
}

#[test]
fn malformed_tables_are_refused_naming_the_field() {
    // unknown field (a typo)
    assert_refused("[mac]\ntolerence = 1e-6\n", &["unknown field", "tolerence"]);
    assert_refused(
        "[mac.walls]\ntop = \"no_slip\"\n",
        &["unknown field", "top"],
    );
    // unknown enum value
    assert_refused(
        "[mac]\npoisson = \"jacobi\"\n",
        &["jacobi", "sor", "pcg", "mgpcg"],
    );
    assert_refused("[mac]\nwall = \"sticky\"\n", &["sticky"]);
    // wrong type
    assert_refused("[mac]\nmax_iterations = \"many\"\n", &["max_iterations"]);
    // out of range, named by validate()
    assert_refused("[mac]\ntolerance = 2.0\n", &["mac.tolerance", "(0, 1)"]);
    assert_refused("[mac]\nsor_omega = 2.0\n", &["mac.sor_omega"]);
    assert_refused("[mac]\ngamma = 1.5\n", &["mac.gamma", "[0, 1]"]);
    assert_refused("[mac]\ncell_size = -0.1\n", &["mac.cell_size"]);
    assert_refused("[mac]\ncfl = 0.0\n", &["mac.cfl"]);
    assert_refused("[mac]\nmax_iterations = 0\n", &["mac.max_iterations"]);
    assert_refused(
        "[mac]\nlid_velocity = [0.0, 1.0, 0.0]\n",
        &["mac.lid_velocity", "y component"],
    );
    assert_refused(
        "[mac]\nlid_velocity = [1.0, 0.0, 0.0]\n[mac.walls]\ny_max = \"free_slip\"\n",
        &["mac.walls.y_max", "no_slip"],
    );
}

#[test]
fn validate_error_names_the_field() {
    let p = MacParams {
        tolerance: 0.0,
        ..Default::default()
    };
    let e = p.validate().unwrap_err();
    assert_eq!(e.field, "tolerance");
    assert!(e.to_string().starts_with("mac.tolerance:"), "{e}");
}

#[test]
fn grid_constructor_refuses_bad_input() {
    use glam::Vec3;
    use macsph_solver::geometry::Aabb;
    use macsph_solver::mac::{MacError, MacGrid};
    let unit = Aabb::new(Vec3::ZERO, Vec3::ONE);
    let bad = MacParams {
        sor_omega: 2.5,
        ..Default::default()
    };
    match MacGrid::new(unit, &bad, 1e-3) {
        Err(MacError::Param(e)) => assert_eq!(e.field, "sor_omega"),
        other => panic!("expected a parameter error, got {other:?}"),
    }
    let e = MacGrid::new(unit, &MacParams::default(), -1.0).unwrap_err();
    assert!(e.to_string().contains("viscosity"), "{e}");
    let flat = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 0.0, 1.0));
    let e = MacGrid::new(flat, &MacParams::default(), 1e-3).unwrap_err();
    assert!(e.to_string().contains("positive size"), "{e}");
    // default cell size: shortest side / 32
    let g = MacGrid::new(
        Aabb::new(Vec3::ZERO, Vec3::new(2.0, 1.0, 0.5)),
        &MacParams::default(),
        1e-3,
    )
    .unwrap();
    assert_eq!(g.dims(), [128, 64, 32]);
}
