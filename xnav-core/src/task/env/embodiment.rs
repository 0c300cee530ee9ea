//! The robot an episode runs: an embodiment sampled from the group's template (or a fixed
//! robot's own), and its simulation built in the episode's field.

use super::*;

/// Embodiment `episode` of environment `index`: its model, its embodiment parameters and the
/// template sample index that names it.
pub(crate) fn embodiment(
    name: &str,
    template: &RobotFile,
    seed: u64,
    index: usize,
    episode: u64,
) -> (RobotModel, Vec<f64>, u64) {
    let sample_index = (derive(seed, &["embodiment-index", &index.to_string(), &episode.to_string()]) >> 16) as usize;
    match template {
        RobotFile::QuadrupedTemplate(t) => {
            let (s, body) = sample_quadruped(name, t, seed, sample_index);
            let model = crate::robot::model::quadruped_from_body(name, &body);
            let params = vec![
                s.trunk_length,
                s.trunk_width,
                s.trunk_height,
                s.trunk_mass,
                s.thigh_radius,
                s.thigh_length,
                s.thigh_mass,
                s.calf_radius,
                s.calf_length,
                s.calf_mass,
            ];
            (model, params, sample_index as u64)
        }
        RobotFile::WheeledTemplate(t) => {
            let (s, body) = sample_wheeled(name, t, seed, sample_index);
            let model = crate::robot::model::wheeled_from_body(name, &body);
            (model, vec![s.base_length, s.base_width, s.base_height, s.base_mass], sample_index as u64)
        }
        _ => panic!("experts train on templates; resolution checks this"),
    }
}

/// The embodiment parameters an expert sees for a fixed robot, in a template sample's order
/// (trunk length, width, height, mass, then thigh and calf radius, length, mass; or a wheeled
/// base's length, width, height, mass): a primitives file's own numbers; for a URDF robot the base
/// link's extent and mass, each leg segment's mass, joint-to-joint length and collision radius
/// (0.02 m where its link has no capsule, cylinder or sphere).
pub fn fixed_embodiment(file: &RobotFile, model: &RobotModel) -> Vec<f64> {
    match file {
        RobotFile::Quadruped(q) => {
            let b = &q.body;
            vec![
                b.trunk.length,
                b.trunk.width,
                b.trunk.height,
                b.trunk.mass,
                b.thigh.radius,
                b.thigh.length,
                b.thigh.mass,
                b.calf.radius,
                b.calf.length,
                b.calf.mass,
            ]
        }
        RobotFile::Wheeled(w) => {
            let b = &w.body.base;
            vec![b.length, b.width, b.height, b.mass]
        }
        _ => {
            let (lo, hi) = model.base_bounds();
            let size = hi - lo;
            let base = vec![size.x, size.y, size.z, model.links[0].mass.mass];
            let Actuation::Legs { feet, .. } = &model.actuation else { return base };
            let radius = |link: usize| {
                model.links[link]
                    .shapes
                    .iter()
                    .find_map(|s| match s.kind {
                        crate::robot::model::ShapeKind::Capsule { radius, .. }
                        | crate::robot::model::ShapeKind::Cylinder { radius, .. }
                        | crate::robot::model::ShapeKind::Sphere { radius } => Some(radius),
                        crate::robot::model::ShapeKind::Box { .. } => None,
                    })
                    .unwrap_or(0.02)
            };
            let (thigh, calf) = (model.joints[1].child, model.joints[2].child);
            let thigh_length = model.joints[2].origin.translation.length();
            let calf_length = feet[0].1.length();
            let mut params = base;
            params.extend([
                radius(thigh),
                thigh_length,
                model.links[thigh].mass.mass,
                radius(calf),
                calf_length,
                model.links[calf].mass.mass,
            ]);
            params
        }
    }
}

/// The world of a field with the robot at the start, facing the goal.
pub(crate) fn build(settings: &Settings, field: &Field, model: RobotModel) -> RobotSim {
    build_with(settings, field, model, None)
}

/// [`build`], with a house's mesh in the world too.
pub(crate) fn build_with(
    settings: &Settings,
    field: &Field,
    model: RobotModel,
    mesh: Option<&crate::world::mesh::TriMesh>,
) -> RobotSim {
    let mut world = new_world(&settings.simulation);
    add_field(&mut world, field);
    if let Some(mesh) = mesh {
        crate::sim::scene::add_trimesh(&mut world, mesh).expect("house meshes are checked when the suite is loaded");
    }
    let yaw = (field.goal.1 - field.start.1).atan2(field.goal.0 - field.start.0);
    let ground = field.terrain.height(field.start.0, field.start.1);
    let mut sim =
        RobotSim::spawn(world, model.clone(), &settings.simulation, field.start.0, field.start.1, ground, yaw);
    if let Ok(targets) = <[f64; 12]>::try_from(model.nominal_q()) {
        sim.set_joint_targets(&targets);
    }
    sim
}
