//! Validation of a parsed scene: ranges and contradictions, each refused with the field's
//! line before any step runs.

use std::path::Path;

use glam::Vec3;

use super::error::{Locator, SceneError};
use super::schema::*;
use crate::geometry::Aabb;
use crate::solid::{Declared, Form, MeshError, Placement, Shape, TriangleMesh};

/// The most particle sets a run can hold (blocks plus run-time selections).
pub const MAX_SETS: usize = 64;

/// The lowest speed of sound accepted, as a multiple of the scene's reference speed
/// `sqrt(|v0|² + 2·g·H)` (`H` the height of the highest fluid above the floor). Below about
/// 10× the density error exceeds 1 %; below 3× the liquid is a gas.
pub const MIN_SOUND_SPEED_RATIO: f32 = 3.0;

/// The most points the particle lattice may have in the container: wall sampling and the
/// filled-domain check visit each once, so this bounds their work (a 2 m cube at 6 mm).
pub const MAX_LATTICE_POINTS: f64 = (1u64 << 25) as f64;

/// The most cells a MAC mesh over the container may have.
pub const MAX_MAC_CELLS: f64 = (1u64 << 24) as f64;

/// The largest surface tension coefficient `γ` accepted (`effects.surface_tension.gamma`).
pub const MAX_SURFACE_TENSION: f32 = 10.0;

fn finite3(v: [f32; 3]) -> bool {
    v.iter().all(|c| c.is_finite())
}

fn check_box(b: &BoxSpec, field: &str, loc: &Locator) -> Result<Aabb, SceneError> {
    if !finite3(b.min) || !finite3(b.max) {
        return Err(loc.error(field, "coordinates must be finite numbers"));
    }
    let a = b.aabb();
    if !a.min.cmplt(a.max).all() {
        return Err(loc.error(
            &format!("{field}.max"),
            format!(
                "must exceed `min` on every axis (min {:?}, max {:?})",
                b.min, b.max
            ),
        ));
    }
    Ok(a)
}

pub fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// The bounding box of a block.
pub fn block_bounds(b: &BlockSpec) -> Option<Aabb> {
    match (&b.box_, &b.sphere) {
        (Some(bx), None) => Some(bx.aabb()),
        (None, Some(s)) => {
            let c = Vec3::from(s.center);
            Some(Aabb::new(
                c - Vec3::splat(s.radius),
                c + Vec3::splat(s.radius),
            ))
        }
        _ => None,
    }
}

/// True when `p` lies in block `b` (its box, faces included, or its ball).
pub fn block_contains(b: &BlockSpec, p: Vec3) -> bool {
    match (&b.box_, &b.sphere) {
        (Some(bx), _) => bx.aabb().contains(p),
        (None, Some(sp)) => (p - Vec3::from(sp.center)).length() <= sp.radius,
        (None, None) => false,
    }
}

/// Validate every table of `spec`, in the order of the scene format's documentation; the first
/// problem found is the error.
pub fn validate(spec: &SceneSpec, loc: &Locator, base: &Path) -> Result<Vec<Declared>, SceneError> {
    let container = check_box(&spec.container, "container", loc)?;
    check_particles(spec, container, loc)?;
    check_fluid(&spec.fluid, loc)?;
    let solids = check_solids(spec, container, loc, base)?;
    let reach = check_blocks(spec, container, &solids, loc)?;
    check_time(&spec.time, loc)?;
    let g = check_effects(spec, &solids, loc)?;
    check_sound_speed(spec, container, reach, g, loc)?;
    check_gauges(spec, container, loc)?;
    check_probes(spec, container, &solids, loc)?;
    check_output(spec, loc)?;
    check_mac(spec, container, loc)?;
    check_forces(spec, loc)?;
    // What the mode needs: `mac` a closed, filled domain; `mixed` its layers and mesh.
    super::layout::check_mode(spec, &solids).map_err(|e| loc.error(&e.field, e.message))?;
    Ok(solids)
}

/// `[particles]` and `[density]`: the spacing, the lattice it puts in the container, `h`.
fn check_particles(spec: &SceneSpec, container: Aabb, loc: &Locator) -> Result<(), SceneError> {
    let s = spec.particles.spacing;
    if !(s.is_finite() && s > 0.0) {
        return Err(loc.error(
            "particles.spacing",
            format!("must be a positive length in metres, got {s}"),
        ));
    }
    if s * 2.0 > container.size().min_element() {
        return Err(loc.error(
            "particles.spacing",
            format!(
                "{s} m is larger than half the container's smallest side ({} m)",
                container.size().min_element()
            ),
        ));
    }
    let lattice: f64 = (0..3)
        .map(|k| (container.size()[k] as f64 / s as f64).ceil())
        .product();
    if lattice > MAX_LATTICE_POINTS {
        return Err(loc.error(
            "particles.spacing",
            format!(
                "{s} m puts {lattice:.3e} lattice points in the container, more than \
                 {MAX_LATTICE_POINTS:.3e}; use a larger spacing"
            ),
        ));
    }
    if let Some(h) = spec.particles.h {
        if !(h.is_finite() && h >= 0.5 * s && h <= 3.0 * s) {
            return Err(loc.error(
                "particles.h",
                format!(
                    "must lie in [0.5, 3] × spacing = [{}, {}] m, got {h}",
                    0.5 * s,
                    3.0 * s
                ),
            ));
        }
    }
    if spec.particles.reorder_every == 0 {
        return Err(loc.error("particles.reorder_every", "must be at least 1"));
    }

    let dd = spec.density.diffusion;
    if !(dd.is_finite() && (0.0..=1.0).contains(&dd)) {
        return Err(loc.error("density.diffusion", format!("must lie in [0, 1], got {dd}")));
    }
    Ok(())
}

/// `[fluid]`: density, speed of sound or `p0`, viscosity.
fn check_fluid(f: &FluidParams, loc: &Locator) -> Result<(), SceneError> {
    if !(f.rest_density.is_finite() && f.rest_density > 0.0) {
        return Err(loc.error(
            "fluid.rest_density",
            format!("must be positive (kg/m³), got {}", f.rest_density),
        ));
    }
    if f.speed_of_sound.is_some() && f.p0.is_some() {
        return Err(loc.error("fluid.p0", "give either `speed_of_sound` or `p0`, not both"));
    }
    if let Some(c) = f.speed_of_sound {
        if !(c.is_finite() && c > 0.0) {
            return Err(loc.error(
                "fluid.speed_of_sound",
                format!("must be positive (m/s), got {c}"),
            ));
        }
    }
    if let Some(p0) = f.p0 {
        if !(p0.is_finite() && p0 > 0.0) {
            return Err(loc.error("fluid.p0", format!("must be positive (Pa), got {p0}")));
        }
    }
    if !(f.viscosity.is_finite() && f.viscosity >= 0.0) {
        return Err(loc.error(
            "fluid.viscosity",
            format!(
                "must be a non-negative kinematic viscosity (m²/s), got {}",
                f.viscosity
            ),
        ));
    }
    Ok(())
}

/// `[[solid]]`: each solid's one shape, its placement and its mesh file, named, inside the
/// container, and small enough against the spacing for its distance field.
fn check_solids(
    spec: &SceneSpec,
    container: Aabb,
    loc: &Locator,
    base: &Path,
) -> Result<Vec<Declared>, SceneError> {
    let mut solids: Vec<Declared> = Vec::new();
    for (i, so) in spec.solids.iter().enumerate() {
        let field = format!("solid[{i}]");
        let name = so.name.clone().unwrap_or_else(|| format!("solid{i}"));
        if !valid_name(&name) {
            return Err(loc.error(
                &format!("{field}.name"),
                format!("`{name}` is not a valid solid name (letters, digits, `_`, `-`)"),
            ));
        }
        if solids.iter().any(|d| d.name == name) {
            return Err(loc.error(
                &format!("{field}.name"),
                format!("solid name `{name}` is used twice"),
            ));
        }
        let shape = solid_shape(so, &field, &name, loc, base)?;
        let bounds = shape.bounds();
        if !container.contains_box(&bounds) {
            return Err(loc.error(
                &field,
                format!(
                    "solid `{name}` lies (partly) outside the container: it spans {:?} to {:?}",
                    bounds.min.to_array(),
                    bounds.max.to_array()
                ),
            ));
        }
        let (cell, pad) = crate::solid::field_grid(spec.particles.spacing, spec.particles.h());
        let nodes = crate::solid::Solid::field_nodes(&shape, cell, pad);
        if nodes > crate::solid::sdf::MAX_NODES {
            return Err(loc.error(
                &field,
                format!(
                    "solid `{name}` is too large for the spacing: its distance field (cells of \
                     half the spacing) would have {nodes:.3e} nodes, more than {:.3e}; use a \
                     larger spacing or split the solid",
                    crate::solid::sdf::MAX_NODES
                ),
            ));
        }
        solids.push(Declared { name, shape });
    }
    Ok(solids)
}

/// One solid's shape: exactly one of a box, `sphere`, `cylinder` or `mesh`, placed.
fn solid_shape(
    so: &SolidSpec,
    field: &str,
    name: &str,
    loc: &Locator,
    base: &Path,
) -> Result<Shape, SceneError> {
    let given = [
        so.min.is_some() || so.max.is_some(),
        so.sphere.is_some(),
        so.cylinder.is_some(),
        so.mesh.is_some(),
    ];
    if given.iter().filter(|&&g| g).count() != 1 {
        return Err(loc.error(
            field,
            format!(
                "solid `{name}` needs exactly one shape: `min` and `max` (a box), `sphere`, \
                 `cylinder` or `mesh`"
            ),
        ));
    }
    for (key, v) in [("rotate", so.rotate), ("translate", so.translate)] {
        if v.is_some_and(|v| !finite3(v)) {
            return Err(loc.error(&format!("{field}.{key}"), "must be finite numbers"));
        }
    }
    if so.scale.is_some() && so.mesh.is_none() {
        return Err(loc.error(
            &format!("{field}.scale"),
            "only a mesh takes `scale`; give a box, sphere or cylinder its own size",
        ));
    }
    let rotation = Placement::rotation_from_degrees(so.rotate.unwrap_or_default());
    let translate = Vec3::from(so.translate.unwrap_or_default());
    let posed = |form: Form, pivot: Vec3| Shape::Posed {
        form,
        placement: Placement {
            pivot,
            translate,
            rotation,
        },
    };
    if so.min.is_some() || so.max.is_some() {
        let (Some(min), Some(max)) = (so.min, so.max) else {
            return Err(loc.error(
                field,
                format!("solid `{name}`: a box needs both `min` and `max`"),
            ));
        };
        let b = check_box(&BoxSpec { min, max }, field, loc)?;
        return Ok(if rotation == glam::Quat::IDENTITY {
            Shape::Aabb(Aabb::new(b.min + translate, b.max + translate))
        } else {
            let (center, half) = (b.center(), 0.5 * b.size());
            posed(Form::Cuboid { center, half }, center)
        });
    }
    if let Some(sp) = so.sphere {
        if !(finite3(sp.center) && sp.radius.is_finite() && sp.radius > 0.0) {
            return Err(loc.error(
                &format!("{field}.sphere"),
                "needs a finite centre and a positive radius",
            ));
        }
        let center = Vec3::from(sp.center);
        return Ok(posed(
            Form::Sphere {
                center,
                radius: sp.radius,
            },
            center,
        ));
    }
    if let Some(cy) = so.cylinder {
        let (from, to) = (Vec3::from(cy.from), Vec3::from(cy.to));
        if !(finite3(cy.from) && finite3(cy.to) && cy.radius.is_finite() && cy.radius > 0.0) {
            return Err(loc.error(
                &format!("{field}.cylinder"),
                "needs finite ends and a positive radius",
            ));
        }
        if (to - from).length() <= 0.0 {
            return Err(loc.error(
                &format!("{field}.cylinder"),
                "its ends `from` and `to` must differ",
            ));
        }
        let form = Form::Cylinder {
            from,
            to,
            radius: cy.radius,
        };
        return Ok(posed(form, 0.5 * (from + to)));
    }
    let file = so.mesh.as_ref().expect("one shape is given");
    let path = base.join(file);
    let at = |e: MeshError| {
        let msg = format!("solid `{name}`, mesh {}: {e}", path.display());
        loc.error(&format!("{field}.mesh"), msg)
    };
    let scale = so.scale.map_or(Vec3::ONE, Scale::vector);
    if !scale.is_finite() || scale.cmpeq(Vec3::ZERO).any() {
        return Err(loc.error(
            &format!("{field}.scale"),
            format!(
                "must be finite and non-zero on every axis, got {:?}",
                scale.to_array()
            ),
        ));
    }
    let mesh = TriangleMesh::load(&path).map_err(at)?;
    mesh.check(true).map_err(at)?;
    let mesh = mesh.scaled(scale);
    let form = Form::mesh(std::sync::Arc::new(mesh)).map_err(at)?;
    Ok(posed(form, Vec3::ZERO))
}

/// How high and how fast the scene's fluid starts: what the speed of sound must dominate.
#[derive(Clone, Copy)]
struct Reach {
    /// The highest block top, metres.
    top: f32,
    /// The largest initial `|v|²`, m²/s².
    speed2: f32,
}

/// `[[block]]`: names, shapes, bounds and velocities.
fn check_blocks(
    spec: &SceneSpec,
    container: Aabb,
    solids: &[Declared],
    loc: &Locator,
) -> Result<Reach, SceneError> {
    let s = spec.particles.spacing;
    if spec.blocks.is_empty() {
        return Err(loc.error("block", "a scene needs at least one `[[block]]` of fluid"));
    }
    if spec.blocks.len() > MAX_SETS {
        return Err(loc.error("block", format!("at most {MAX_SETS} blocks")));
    }
    let mut reach = Reach {
        top: container.min.y,
        speed2: 0.0,
    };
    for (i, b) in spec.blocks.iter().enumerate() {
        let field = format!("block[{i}]");
        if !valid_name(&b.name) {
            return Err(loc.error(
                &format!("{field}.name"),
                format!(
                    "`{}` is not a valid set name (letters, digits, `_`, `-`)",
                    b.name
                ),
            ));
        }
        if spec.blocks[..i].iter().any(|o| o.name == b.name) {
            return Err(loc.error(
                &format!("{field}.name"),
                format!("set name `{}` is used twice", b.name),
            ));
        }
        let bounds = match (&b.box_, &b.sphere) {
            (Some(bx), None) => check_box(bx, &format!("{field}.box"), loc)?,
            (None, Some(sp)) => {
                if !finite3(sp.center) || !sp.radius.is_finite() || sp.radius <= 0.0 {
                    return Err(loc.error(
                        &format!("{field}.sphere"),
                        "needs a finite centre and a positive radius",
                    ));
                }
                block_bounds(b).expect("sphere")
            }
            (Some(_), Some(_)) => {
                return Err(loc.error(&field, "give either `box` or `sphere`, not both"))
            }
            (None, None) => {
                return Err(loc.error(
                    &field,
                    "needs a shape: `box = { min, max }` or `sphere = { center, radius }`",
                ))
            }
        };
        if !container.contains_box(&bounds) {
            return Err(loc.error(
                &field,
                format!("block `{}` lies (partly) outside the container", b.name),
            ));
        }
        if bounds.size().max_element() < s {
            return Err(loc.error(
                &field,
                format!("block `{}` is smaller than one particle spacing", b.name),
            ));
        }
        if (solids.iter()).any(|so| matches!(so.shape, Shape::Aabb(b) if b.contains_box(&bounds))) {
            return Err(loc.error(
                &field,
                format!("block `{}` lies entirely inside a solid", b.name),
            ));
        }
        if !finite3(b.velocity) {
            return Err(loc.error(&format!("{field}.velocity"), "must be finite"));
        }
        if let Some(from) = b.fill_from {
            check_fill_from(b, from, s, solids, &format!("{field}.fill_from"), loc)?;
        }
        reach.top = reach.top.max(bounds.max.y);
        reach.speed2 = reach.speed2.max(Vec3::from(b.velocity).length_squared());
    }
    Ok(reach)
}

/// A block's `fill_from`: finite, inside the block, at least a spacing `s` outside every solid
/// (so that the lattice point nearest it is liquid).
fn check_fill_from(
    b: &BlockSpec,
    from: [f32; 3],
    s: f32,
    solids: &[Declared],
    at: &str,
    loc: &Locator,
) -> Result<(), SceneError> {
    if !finite3(from) {
        return Err(loc.error(at, "must be finite"));
    }
    let p = Vec3::from(from);
    if !block_contains(b, p) {
        return Err(loc.error(at, format!("{from:?} is not inside block `{}`", b.name)));
    }
    if let Some(so) = solids.iter().find(|so| so.shape.signed_distance(p) < s) {
        return Err(loc.error(
            at,
            format!(
                "{from:?} lies inside solid `{}` or within a spacing ({s} m) of it; give a point \
                 of the space the liquid fills",
                so.name
            ),
        ));
    }
    Ok(())
}

/// `[time]`: Courant factor, step bound, end.
fn check_time(t: &TimeParams, loc: &Locator) -> Result<(), SceneError> {
    if !(t.cfl.is_finite() && t.cfl > 0.0 && t.cfl <= 1.0) {
        return Err(loc.error("time.cfl", format!("must lie in (0, 1], got {}", t.cfl)));
    }
    if !(t.max_dt.is_finite() && t.max_dt > 0.0 && t.max_dt <= 0.1) {
        return Err(loc.error(
            "time.max_dt",
            format!("must lie in (0, 0.1] s, got {}", t.max_dt),
        ));
    }
    if !(t.end.is_finite() && t.end > 0.0) {
        return Err(loc.error(
            "time.end",
            format!("must be a positive time in seconds, got {}", t.end),
        ));
    }
    Ok(())
}

/// `[effects]`: gravity, viscosity, surface tension, wall friction; returns `|g|`, m/s².
fn check_effects(spec: &SceneSpec, solids: &[Declared], loc: &Locator) -> Result<f32, SceneError> {
    let mut g = 0.0;
    if let Some(gr) = &spec.effects.gravity {
        if !finite3(gr.acceleration) || Vec3::from(gr.acceleration).length() > 1000.0 {
            return Err(loc.error(
                "effects.gravity.acceleration",
                "must be finite and below 1000 m/s²",
            ));
        }
        g = Vec3::from(gr.acceleration).length();
    }
    let (coef, value) = match spec.effects.viscosity {
        Some(ViscositySpec::Artificial { alpha }) => ("alpha", alpha),
        Some(ViscositySpec::Xsph { epsilon }) => ("epsilon", epsilon),
        None => ("", 0.0),
    };
    if !(value.is_finite() && (0.0..=1.0).contains(&value)) {
        return Err(loc.error(
            &format!("effects.viscosity.{coef}"),
            format!("must lie in [0, 1], got {value}"),
        ));
    }
    if let Some(st) = &spec.effects.surface_tension {
        if !(st.gamma.is_finite() && (0.0..=MAX_SURFACE_TENSION).contains(&st.gamma)) {
            return Err(loc.error(
                "effects.surface_tension.gamma",
                format!("must lie in [0, {MAX_SURFACE_TENSION}], got {}", st.gamma),
            ));
        }
        if spec.mode == Mode::Mac {
            return Err(loc.error(
                "effects.surface_tension",
                "acts between SPH particles, and mode \"mac\" has none (use \"sph\" or \"mixed\")",
            ));
        }
    }

    if let Some(f) = &spec.effects.wall_friction {
        if !(f.alpha.is_finite() && (0.0..=1.0).contains(&f.alpha)) {
            return Err(loc.error(
                "effects.wall_friction.alpha",
                format!("must lie in [0, 1], got {}", f.alpha),
            ));
        }
        if f.walls.as_ref().is_some_and(|w| w.is_empty()) {
            return Err(loc.error(
                "effects.wall_friction.walls",
                "names no wall: list at least one (\"y_min\" for the floor) or leave it out for every wall",
            ));
        }
        let unknown = (f.walls.iter().flatten()).find_map(|w| match w {
            RoughWall::Solid(name) if !solids.iter().any(|d| d.name == *name) => Some(name),
            _ => None,
        });
        if let Some(name) = unknown {
            let solids: Vec<&str> = solids.iter().map(|d| d.name.as_str()).collect();
            return Err(loc.error(
                "effects.wall_friction.walls",
                format!(
                    "`{name}` is no wall of the scene: name a container face ({}), \"solids\" \
                     for every solid, or a solid ({})",
                    RoughWall::FACES.map(|f| f.name().to_string()).join(", "),
                    if solids.is_empty() {
                        "the scene has none".to_string()
                    } else {
                        solids.join(", ")
                    }
                ),
            ));
        }
    }
    Ok(g)
}

/// The speed of sound must dominate the flow's speeds: the blocks' and what gravity gives
/// falling from the highest.
fn check_sound_speed(
    spec: &SceneSpec,
    container: Aabb,
    reach: Reach,
    g: f32,
    loc: &Locator,
) -> Result<(), SceneError> {
    let f = &spec.fluid;
    let v_ref = (reach.speed2 + 2.0 * g * (reach.top - container.min.y)).sqrt();
    let c0 = f.c0();
    if v_ref > 0.0 && c0 < MIN_SOUND_SPEED_RATIO * v_ref {
        let field = if f.p0.is_some() {
            "fluid.p0"
        } else {
            "fluid.speed_of_sound"
        };
        return Err(loc.error(
            field,
            format!(
                "speed of sound {c0:.2} m/s is below {MIN_SOUND_SPEED_RATIO} × the scene's reference speed {v_ref:.2} m/s \
                 (sqrt(|v0|² + 2gH)); the liquid would behave as a gas"
            ),
        ));
    }
    Ok(())
}

/// An instrument's `name` (a `kind` such as `gauge`, at `field`): valid, and not one of the
/// `earlier` names of its kind.
fn check_instrument_name<'a>(
    kind: &str,
    name: &str,
    mut earlier: impl Iterator<Item = &'a str>,
    field: &str,
    loc: &Locator,
) -> Result<(), SceneError> {
    let at = format!("{field}.name");
    if !valid_name(name) {
        return Err(loc.error(
            &at,
            format!("`{name}` is not a valid {kind} name (1 to 64 letters, digits, `_`, `-`)"),
        ));
    }
    if earlier.any(|o| o == name) {
        return Err(loc.error(&at, format!("{kind} name `{name}` is used twice")));
    }
    Ok(())
}

/// `[[gauge]]`: names, and positions inside the container.
fn check_gauges(spec: &SceneSpec, container: Aabb, loc: &Locator) -> Result<(), SceneError> {
    for (i, gs) in spec.gauges.iter().enumerate() {
        let field = format!("gauge[{i}]");
        let earlier = spec.gauges[..i].iter().map(|o| o.name.as_str());
        check_instrument_name("gauge", &gs.name, earlier, &field, loc)?;
        let inside = |v: f32, lo: f32, hi: f32| v.is_finite() && v > lo && v < hi;
        if !inside(gs.x, container.min.x, container.max.x) {
            return Err(loc.error(&format!("{field}.x"), "must lie inside the container"));
        }
        if !inside(gs.z, container.min.z, container.max.z) {
            return Err(loc.error(&format!("{field}.z"), "must lie inside the container"));
        }
    }
    Ok(())
}

/// `[[probe]]`: names, points inside the container (its faces included) and not deep inside a
/// solid (more than half a spacing), filters.
fn check_probes(
    spec: &SceneSpec,
    container: Aabb,
    solids: &[Declared],
    loc: &Locator,
) -> Result<(), SceneError> {
    let s = spec.particles.spacing;
    for (i, ps) in spec.probes.iter().enumerate() {
        let field = format!("probe[{i}]");
        let earlier = spec.probes[..i].iter().map(|o| o.name.as_str());
        check_instrument_name("probe", &ps.name, earlier, &field, loc)?;
        let at = format!("{field}.at");
        if !finite3(ps.at) {
            return Err(loc.error(&at, "must be finite"));
        }
        let p = Vec3::from(ps.at);
        if !container.contains(p) {
            return Err(loc.error(&at, format!("{:?} lies outside the container", ps.at)));
        }
        if let Some(so) = solids
            .iter()
            .find(|so| so.shape.signed_distance(p) < -0.5 * s)
        {
            return Err(loc.error(
                &at,
                format!(
                    "{:?} lies inside solid `{}`, more than half a spacing ({} m) from its \
                     surface; put the probe in the liquid or on the solid's face",
                    ps.at,
                    so.name,
                    0.5 * s
                ),
            ));
        }
        if let Some(t) = ps.filter {
            if !(t.is_finite() && t > 0.0) {
                return Err(loc.error(
                    &format!("{field}.filter"),
                    format!("must be a positive time in seconds, got {t}"),
                ));
            }
        }
    }
    Ok(())
}

/// `[output]`: the frame rate.
fn check_output(spec: &SceneSpec, loc: &Locator) -> Result<(), SceneError> {
    let fps = spec.output.fps;
    if !(fps.is_finite() && fps > 0.0 && fps <= 10_000.0) {
        return Err(loc.error(
            "output.fps",
            format!("must lie in (0, 10000] frames per simulated second, got {fps}"),
        ));
    }
    Ok(())
}

/// `[mac]`, in every mode (a typo is an error even where it is unused), and the mesh size.
fn check_mac(spec: &SceneSpec, container: Aabb, loc: &Locator) -> Result<(), SceneError> {
    if let Err(e) = spec.mac.validate() {
        return Err(loc.error(&format!("mac.{}", e.field), e.message));
    }
    if let Some(cell) = spec.mac.cell_size {
        let cells: f64 = (0..3)
            .map(|k| (container.size()[k] as f64 / cell).ceil())
            .product();
        if cells > MAX_MAC_CELLS {
            return Err(loc.error(
                "mac.cell_size",
                format!(
                    "{cell} m gives a mesh of {cells:.3e} cells over the container, more than \
                     {MAX_MAC_CELLS:.3e}; use larger cells"
                ),
            ));
        }
    }
    Ok(())
}

/// `[[force]]`: the set, the push, the times; no two on one set at once.
fn check_forces(spec: &SceneSpec, loc: &Locator) -> Result<(), SceneError> {
    for (i, fs) in spec.forces.iter().enumerate() {
        let field = format!("force[{i}]");
        if !spec.blocks.iter().any(|b| b.name == fs.set) {
            return Err(loc.error(
                &format!("{field}.set"),
                format!("no block is named `{}`", fs.set),
            ));
        }
        match (fs.acceleration, fs.force) {
            (Some(a), None) => {
                if !finite3(a) || Vec3::from(a).length() > crate::effects::timed_force::MAX_ACCEL {
                    return Err(loc.error(
                        &format!("{field}.acceleration"),
                        "must be finite and below 1000 m/s²",
                    ));
                }
            }
            (None, Some(f)) => {
                if !finite3(f) {
                    return Err(loc.error(&format!("{field}.force"), "must be finite, in N"));
                }
            }
            (Some(_), Some(_)) => {
                return Err(loc.error(
                    &format!("{field}.force"),
                    "give `acceleration` (m/s²) or `force` (N), not both",
                ))
            }
            (None, None) => {
                return Err(loc.error(
                    &field,
                    "needs `acceleration` (m/s²) or `force` (N, spread over the set's mass)",
                ))
            }
        }
        if !(fs.start.is_finite() && fs.start >= 0.0) {
            return Err(loc.error(
                &format!("{field}.start"),
                format!("must be a time ≥ 0 in seconds, got {}", fs.start),
            ));
        }
        if let Some(end) = fs.end {
            if !(end.is_finite() && end > fs.start) {
                return Err(loc.error(
                    &format!("{field}.end"),
                    format!("must be a time after `start` ({} s), got {end}", fs.start),
                ));
            }
        }
        let end = fs.end.unwrap_or(f64::INFINITY);
        if let Some(j) = spec.forces[..i].iter().position(|o| {
            o.set == fs.set && o.start < end && fs.start < o.end.unwrap_or(f64::INFINITY)
        }) {
            return Err(loc.error(
                &format!("{field}.start"),
                format!(
                    "overlaps force[{j}] on the same set `{}`: one force acts on a set at a time",
                    fs.set
                ),
            ));
        }
    }
    Ok(())
}
