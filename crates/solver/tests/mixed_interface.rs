//! Where the grid takes the interface velocity from SPH (eq. 9): the normal velocity on a face
//! between the grid's fluid and a node's cell is interpolated at the face's centre, half a cell
//! under the node. Taken at the node, it was imposed too fast under the drop's impact (the
//! vertical velocity there changes by about 40 % over half a cell), and the mixed crater went
//! about 10 mm deeper than the pure-SPH one.

mod common;

use common::scene::tank;
use glam::Vec3;
use macsph_solver::scene::Scene;
use macsph_solver::world::World;

/// 0.2 × 0.4 m of water, quasi-2D (0.05 m thick), spacing 0.01 m, cells of 0.025 m; the limit
/// 0.15 m below the surface, so the nodes sit 0.09 m under it, in full SPH support.
fn tank_scene() -> String {
    tank([0.2, 0.45, 0.05], 0.01)
        .mode("mixed")
        .sound(30.0)
        .block("water", [0.0, 0.0, 0.0], [0.2, 0.4, 0.05])
        .end(1.0)
        .gravity()
        .field("mixed", "depth = 0.15")
        .field("mac", "cell_size = 0.025")
        .text()
}

/// The SPH velocity field set on every particle: vertical, linear in height, 2 s⁻¹.
fn field(x: Vec3) -> f32 {
    2.0 * (x.y - 0.3)
}

/// With a vertical velocity that changes linearly with height, every node's lower face (the
/// interface under it) takes the field's value at the face's centre, within a tenth of the
/// half-cell difference that taking it at the node would make; the nodes' centre values stay
/// the field's at the node.
#[test]
fn interface_velocity_is_taken_at_the_face_not_at_the_node() {
    let scene = Scene::from_text(&tank_scene()).expect("scene");
    let mut world = World::new(scene).expect("world");
    for i in 0..world.particles().len() {
        let v = Vec3::new(0.0, field(world.particles().x[i]), 0.0);
        world.particles_mut().v[i] = v;
        world.particles_mut().v_half[i] = v;
    }
    world.step().expect("step");
    let c = world.coupling().expect("mixed run");
    let nodes = &c.nodes;
    let cell = world.mac_grid().expect("grid").cell_size() as f32;
    let offset = 2.0 * 0.5 * cell; // the field's change over half a cell
    let mut checked = 0;
    for (q, node) in nodes.nodes.iter().enumerate() {
        // Bit 2: the lower face along y.
        if !nodes.active[q] || nodes.exposed[q] & (1 << 2) == 0 {
            continue;
        }
        let face = node.x - Vec3::new(0.0, 0.5 * cell, 0.0);
        let got = nodes.values[q].lower.y as f32;
        let want = field(face);
        assert!(
            (got - want).abs() < 0.1 * offset,
            "node {q} at {:?}: lower-face velocity {got}, the field there is {want} (at the node {})",
            node.x,
            field(node.x)
        );
        let centre = nodes.values[q].vel.y as f32;
        assert!(
            (centre - field(node.x)).abs() < 0.1 * offset,
            "node {q}: centre velocity {centre}, the field there is {}",
            field(node.x)
        );
        checked += 1;
    }
    assert_eq!(
        checked,
        8 * 2,
        "every column's node has its lower face on the interface"
    );
}
