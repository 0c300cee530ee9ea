//! URDF-backed robots: a URDF gives links, masses, inertias, collision shapes and joints; the RON
//! file maps joint names onto xnav's canonical parts and adds what URDF lacks.
//!
//! Links joined by fixed joints (and by any movable joint that is not mapped, e.g. a Create 3's
//! wheel-drop slider, frozen at zero with a warning) are merged into one rigid body, masses and
//! inertias combined. A quadruped keeps its 12 mapped leg joints; a wheeled robot becomes one
//! rigid body whose wheels are contact shapes (see `crate::sim` for the drive).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DMat3, DQuat, DVec3, EulerRot};

use super::model::{Actuation, Joint, LEGS, Link, MassProps, Pose, RobotModel, Shape, ShapeKind};
use crate::config::robot::{MeshBox, RobotKind, UrdfModel, UrdfQuadruped, UrdfRobot, UrdfWheeled};
use crate::world::mesh::MeshError;

/// Why a URDF-backed robot could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfError {
    /// What is wrong, naming the link, joint or file.
    pub message: String,
}

impl std::fmt::Display for UrdfError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for UrdfError {}

fn err<T>(message: impl Into<String>) -> Result<T, UrdfError> {
    Err(UrdfError { message: message.into() })
}

fn pose_of(p: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = p.xyz.0;
    let [roll, pitch, yaw] = p.rpy.0;
    Pose::new(DVec3::new(x, y, z), DQuat::from_euler(EulerRot::ZYX, yaw, pitch, roll))
}

/// A model built from a URDF, with the warnings met on the way.
#[derive(Debug, Clone)]
pub struct UrdfImport {
    /// The model.
    pub model: RobotModel,
    /// What the import could not take over as written (meshes replaced by boxes, …).
    pub warnings: Vec<String>,
}

/// Loads the URDF named by `robot` (a path relative to `ron_dir`) and builds the model.
pub fn import(name: &str, robot: &UrdfRobot, ron_dir: &Path) -> Result<UrdfImport, UrdfError> {
    let path = ron_dir.join(&robot.urdf);
    let text =
        std::fs::read_to_string(&path).or_else(|e| err(format!("cannot read the URDF {}: {e}", path.display())))?;
    if let Some(depth) = nesting_beyond(&text, MAX_URDF_DEPTH) {
        return err(format!(
            "{} nests its elements {depth} deep (at most {MAX_URDF_DEPTH}): not a robot description",
            path.display()
        ));
    }
    let urdf = urdf_rs::read_from_string(&without_visuals(&text))
        .or_else(|e| err(format!("{} is not a valid URDF: {e}", path.display())))?;
    let urdf_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    build(name, robot, &urdf, &urdf_dir)
}

/// Element nesting no robot description needs; the XML reader recurses per level, and a file
/// nested thousands deep would overflow its stack.
const MAX_URDF_DEPTH: usize = 64;

/// The element depth of `xml` once it passes `limit`, if it does: a scan of tags, not a parse
/// (comments, declarations and self-closing tags do not nest).
fn nesting_beyond(xml: &str, limit: usize) -> Option<usize> {
    let bytes = xml.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while let Some(offset) = bytes[i..].iter().position(|&b| b == b'<') {
        let start = i + offset;
        let end = bytes[start..].iter().position(|&b| b == b'>').map_or(bytes.len(), |e| start + e);
        let tag = &bytes[start + 1..end.min(bytes.len())];
        match tag.first() {
            Some(b'/') => depth = depth.saturating_sub(1),
            Some(b'?') | Some(b'!') => {}
            _ if tag.last() == Some(&b'/') => {}
            _ => {
                depth += 1;
                if depth > limit {
                    return Some(depth);
                }
            }
        }
        i = (end + 1).min(bytes.len());
    }
    None
}

/// The URDF text without its `<visual>` elements: xnav needs only collisions and inertias, and
/// some published URDFs carry visual markup that urdf-rs rejects (e.g. two materials).
fn without_visuals(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    loop {
        let comment = rest.find("<!--");
        let visual = rest.find("<visual").filter(|&v| {
            // `<visual>` or `<visual ` only, not e.g. `<visualization>`.
            matches!(rest[v + "<visual".len()..].chars().next(), Some('>' | ' ' | '\n' | '\t' | '\r' | '/'))
        });
        let (start, end) = match (comment, visual) {
            (Some(c), v) if v.is_none_or(|v| c < v) => {
                let end = rest[c..].find("-->").map_or(rest.len(), |e| c + e + 3);
                (c, end)
            }
            (_, Some(v)) => {
                let tag_end = rest[v..].find('>').map_or(rest.len(), |e| v + e);
                let end = if rest[..tag_end].ends_with('/') {
                    tag_end + 1
                } else {
                    rest[v..].find("</visual>").map_or(rest.len(), |e| v + e + "</visual>".len())
                };
                (v, end)
            }
            _ => break,
        };
        out.push_str(&rest[..start]);
        rest = &rest[end.min(rest.len())..];
    }
    out.push_str(rest);
    out
}

/// Builds the model from a parsed URDF (`urdf_dir` resolves relative mesh paths).
pub fn build(name: &str, robot: &UrdfRobot, urdf: &urdf_rs::Robot, urdf_dir: &Path) -> Result<UrdfImport, UrdfError> {
    let mut warnings = Vec::new();
    let link_index: HashMap<&str, usize> = urdf.links.iter().enumerate().map(|(i, l)| (l.name.as_str(), i)).collect();
    for joint in &urdf.joints {
        for (role, link) in [("parent", &joint.parent.link), ("child", &joint.child.link)] {
            if !link_index.contains_key(link.as_str()) {
                return err(format!(
                    "joint {:?} names a {role} link {link:?} that the URDF does not define",
                    joint.name
                ));
            }
        }
    }
    let base_link = match &robot.model {
        UrdfModel::Quadruped(q) => &q.base_link,
        UrdfModel::Wheeled(w) => &w.base_link,
    };
    if !link_index.contains_key(base_link.as_str()) {
        return err(format!(
            "base_link {base_link:?} is not a link of the URDF; its links are: {}",
            urdf.links.iter().map(|l| l.name.as_str()).collect::<Vec<_>>().join(", ")
        ));
    }

    // Which joints stay movable: the 12 leg joints of a quadruped, none for a wheeled robot.
    let actuated: Vec<String> = match &robot.model {
        UrdfModel::Quadruped(q) => canonical_joint_names(q),
        UrdfModel::Wheeled(_) => Vec::new(),
    };
    for wanted in &actuated {
        match urdf.joints.iter().find(|j| &j.name == wanted) {
            None => {
                let q = match &robot.model {
                    UrdfModel::Quadruped(q) => q,
                    UrdfModel::Wheeled(_) => unreachable!(),
                };
                return err(format!(
                    "the joint pattern {:?} gives {wanted:?}, which matches no joint of the URDF; its joints are: {}",
                    q.naming.pattern,
                    urdf.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", ")
                ));
            }
            Some(j) if !matches!(j.joint_type, urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous) => {
                return err(format!("{wanted:?} is a {:?} joint; leg joints must be revolute", j.joint_type));
            }
            Some(_) => {}
        }
    }

    // Walk the tree from the base: every link belongs to a body (0 = base, k + 1 = the child of
    // actuated joint k) at a pose in that body's frame.
    let mut body_of: Vec<Option<(usize, Pose)>> = vec![None; urdf.links.len()];
    body_of[link_index[base_link.as_str()]] = Some((0, Pose::IDENTITY));
    let mut joint_models: Vec<Option<Joint>> = vec![None; actuated.len()];
    let mut pending: Vec<&urdf_rs::Joint> = urdf.joints.iter().collect();
    let mut progressed = true;
    while progressed {
        progressed = false;
        pending.retain(|joint| {
            let parent = link_index[joint.parent.link.as_str()];
            let child = link_index[joint.child.link.as_str()];
            let Some((parent_body, parent_pose)) = body_of[parent] else { return true };
            let origin = parent_pose.mul(&pose_of(&joint.origin));
            if let Some(k) = actuated.iter().position(|n| n == &joint.name) {
                body_of[child] = Some((k + 1, Pose::IDENTITY));
                let [ax, ay, az] = joint.axis.xyz.0;
                let limits = matches!(joint.joint_type, urdf_rs::JointType::Revolute)
                    .then_some((joint.limit.lower, joint.limit.upper));
                joint_models[k] = Some(Joint {
                    name: joint.name.clone(),
                    parent: parent_body,
                    child: k + 1,
                    origin,
                    axis: DVec3::new(ax, ay, az),
                    limits,
                    torque_limit: joint.limit.effort,
                    velocity_limit: joint.limit.velocity,
                });
            } else {
                if !matches!(joint.joint_type, urdf_rs::JointType::Fixed) && !is_wheel(&robot.model, &joint.name) {
                    warnings.push(format!(
                        "joint {:?} ({:?}) is not mapped to a canonical part: frozen at 0",
                        joint.name, joint.joint_type
                    ));
                }
                body_of[child] = Some((parent_body, origin));
            }
            progressed = true;
            false
        });
    }
    for joint in &pending {
        warnings.push(format!("joint {:?} is not connected to the base {base_link:?}: ignored", joint.name));
    }

    let bodies = actuated.len() + 1;
    let mut links: Vec<Link> = (0..bodies)
        .map(|b| Link {
            name: if b == 0 {
                base_link.clone()
            } else {
                urdf.joints.iter().find(|j| j.name == actuated[b - 1]).map(|j| j.child.link.clone()).unwrap_or_default()
            },
            mass: MassProps::ZERO,
            shapes: Vec::new(),
        })
        .collect();
    let wheeled = matches!(robot.model, UrdfModel::Wheeled(_));
    let wheel_links: Vec<&str> =
        urdf.joints.iter().filter(|j| is_wheel(&robot.model, &j.name)).map(|j| j.child.link.as_str()).collect();
    // The shapes of each URDF link, with their body, for finding feet and wheels afterwards.
    let mut shapes_of: HashMap<&str, Vec<(usize, Shape)>> = HashMap::new();
    for (i, link) in urdf.links.iter().enumerate() {
        let Some((body, pose)) = body_of[i] else { continue };
        let inertial = &link.inertial;
        if inertial.mass.value > 0.0 {
            let ine = &inertial.inertia;
            let inertia = DMat3::from_cols(
                DVec3::new(ine.ixx, ine.ixy, ine.ixz),
                DVec3::new(ine.ixy, ine.iyy, ine.iyz),
                DVec3::new(ine.ixz, ine.iyz, ine.izz),
            );
            let local = MassProps { mass: inertial.mass.value, com: DVec3::ZERO, inertia };
            let in_body = local.transformed(&pose.mul(&pose_of(&inertial.origin)));
            links[body].mass = links[body].mass.combine(&in_body);
        }
        for collision in &link.collision {
            let shape_pose = pose.mul(&pose_of(&collision.origin));
            if let Some((kind, offset)) =
                shape_of(&collision.geometry, &link.name, &robot.mesh_boxes, urdf_dir, inertial, &mut warnings)
            {
                // A wheeled robot rests on frictionless wheels and casters (spheres); its drive
                // moves the base (see crate::sim).
                let carries =
                    wheeled && (wheel_links.contains(&link.name.as_str()) || matches!(kind, ShapeKind::Sphere { .. }));
                let shape = Shape { kind, pose: shape_pose.mul(&offset), friction: if carries { 0.0 } else { 0.5 } };
                links[body].shapes.push(shape);
                shapes_of.entry(link.name.as_str()).or_default().push((body, shape));
            }
        }
    }
    if (links[0].mass.mass) <= 0.0 {
        return err(format!("the base link {base_link:?} and the links fixed to it have no mass"));
    }

    let model = match &robot.model {
        UrdfModel::Quadruped(q) => {
            let joints: Vec<Joint> =
                joint_models.into_iter().map(|j| j.expect("every actuated joint was reached")).collect();
            for j in &joints {
                if j.parent != 0 && joints.iter().all(|other| other.child != j.parent) {
                    return err(format!("leg joint {:?} does not hang from the base or another leg joint", j.name));
                }
            }
            let mut feet = [(0usize, DVec3::ZERO, 0.0); 4];
            for (leg, foot) in feet.iter_mut().enumerate() {
                let foot_name = q.naming.foot_link.replace("{leg}", leg_name(q, leg));
                let Some(&index) = link_index.get(foot_name.as_str()) else {
                    return err(format!(
                        "the foot link pattern {:?} gives {foot_name:?}, which is not a link of the URDF",
                        q.naming.foot_link
                    ));
                };
                let Some((body, pose)) = body_of[index] else {
                    return err(format!("foot link {foot_name:?} is not connected to the base"));
                };
                let sphere = shapes_of.get(foot_name.as_str()).and_then(|s| {
                    s.iter().find_map(|(_, shape)| match shape.kind {
                        ShapeKind::Sphere { radius } => Some((shape.pose.translation, radius)),
                        _ => None,
                    })
                });
                let (centre, radius) = sphere.unwrap_or_else(|| {
                    warnings
                        .push(format!("foot link {foot_name:?} has no collision sphere: a 2 cm foot sphere is added"));
                    links[body].shapes.push(Shape { kind: ShapeKind::Sphere { radius: 0.02 }, pose, friction: 1.0 });
                    (pose.translation, 0.02)
                });
                for shape in links[body].shapes.iter_mut() {
                    if matches!(shape.kind, ShapeKind::Sphere { .. })
                        && (shape.pose.translation - centre).length() < 1e-9
                    {
                        shape.friction = 1.0;
                    }
                }
                *foot = (body, centre, radius);
            }
            let standing = q.standing_pose.canonical();
            RobotModel {
                name: name.to_string(),
                kind: RobotKind::Quadruped,
                links,
                joints,
                actuation: Actuation::Legs {
                    kp: q.pd_gains.kp,
                    kd: q.pd_gains.kd,
                    action_scale: q.action_scale,
                    standing_pose: standing,
                    feet,
                },
                camera: q.camera.clone(),
            }
        }
        UrdfModel::Wheeled(w) => {
            let (radius, track) = wheel_geometry(w, urdf, &link_index, &body_of, &shapes_of)?;
            RobotModel {
                name: name.to_string(),
                kind: RobotKind::Wheeled,
                links: vec![links.swap_remove(0)],
                joints: Vec::new(),
                actuation: Actuation::Drive { limits: w.limits, model: w.drive, wheel_radius: radius, track },
                camera: w.camera.clone(),
            }
        }
    };
    Ok(UrdfImport { model, warnings })
}

fn leg_name(q: &UrdfQuadruped, leg: usize) -> &str {
    match leg {
        0 => &q.naming.legs.front_left,
        1 => &q.naming.legs.front_right,
        2 => &q.naming.legs.rear_left,
        _ => &q.naming.legs.rear_right,
    }
}

/// The URDF names of the 12 leg joints, in canonical order (FL, FR, RL, RR × hip, thigh, calf).
pub fn canonical_joint_names(q: &UrdfQuadruped) -> Vec<String> {
    let mut names = Vec::with_capacity(12);
    for leg in 0..LEGS.len() {
        for joint in [&q.naming.joints.hip, &q.naming.joints.thigh, &q.naming.joints.calf] {
            names.push(q.naming.pattern.replace("{leg}", leg_name(q, leg)).replace("{joint}", joint));
        }
    }
    names
}

/// `*` matches any run of characters.
fn matches_glob(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let mut rest = name;
    for (i, part) in parts.iter().enumerate() {
        if i == 0 {
            let Some(r) = rest.strip_prefix(part) else { return false };
            rest = r;
        } else if i == parts.len() - 1 {
            return rest.ends_with(part);
        } else if let Some(at) = rest.find(part) {
            rest = &rest[at + part.len()..];
        } else {
            return false;
        }
    }
    true
}

fn is_wheel(model: &UrdfModel, joint: &str) -> bool {
    match model {
        UrdfModel::Wheeled(w) => w.left_wheels.iter().chain(&w.right_wheels).any(|p| matches_glob(p, joint)),
        UrdfModel::Quadruped(_) => false,
    }
}

/// Wheel radius and track from the mapped wheel joints and their links' cylinders.
fn wheel_geometry(
    w: &UrdfWheeled,
    urdf: &urdf_rs::Robot,
    link_index: &HashMap<&str, usize>,
    body_of: &[Option<(usize, Pose)>],
    shapes_of: &HashMap<&str, Vec<(usize, Shape)>>,
) -> Result<(f64, f64), UrdfError> {
    let mut side_y = [Vec::new(), Vec::new()];
    let mut radius = None;
    for (side, patterns) in [&w.left_wheels, &w.right_wheels].into_iter().enumerate() {
        for pattern in patterns {
            let found: Vec<&urdf_rs::Joint> = urdf.joints.iter().filter(|j| matches_glob(pattern, &j.name)).collect();
            if found.is_empty() {
                return err(format!(
                    "the wheel pattern {pattern:?} matches no joint of the URDF; its joints are: {}",
                    urdf.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", ")
                ));
            }
            for joint in found {
                let child = link_index[joint.child.link.as_str()];
                if let Some((_, pose)) = body_of[child] {
                    side_y[side].push(pose.translation.y);
                }
                if let Some(shapes) = shapes_of.get(joint.child.link.as_str()) {
                    for (_, s) in shapes {
                        if let ShapeKind::Cylinder { radius: r, .. } = s.kind {
                            radius = Some(r);
                        }
                    }
                }
            }
        }
    }
    let mean = |v: &Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let track = (mean(&side_y[0]) - mean(&side_y[1])).abs();
    if track <= 0.0 {
        return err("the left and right wheels are not apart: check left_wheels and right_wheels");
    }
    let radius = radius.ok_or_else(|| UrdfError {
        message: "no wheel link has a collision cylinder to give the wheel radius".into(),
    })?;
    Ok((radius, track))
}

/// A collision shape from URDF geometry, with an extra offset (a mesh box's centre).
fn shape_of(
    geometry: &urdf_rs::Geometry,
    link: &str,
    mesh_boxes: &[MeshBox],
    urdf_dir: &Path,
    inertial: &urdf_rs::Inertial,
    warnings: &mut Vec<String>,
) -> Option<(ShapeKind, Pose)> {
    use urdf_rs::Geometry as G;
    match geometry {
        G::Box { size } => Some((ShapeKind::Box { half_extents: DVec3::from_array(size.0) * 0.5 }, Pose::IDENTITY)),
        G::Sphere { radius } => Some((ShapeKind::Sphere { radius: *radius }, Pose::IDENTITY)),
        G::Cylinder { radius, length } => {
            Some((ShapeKind::Cylinder { half_height: 0.5 * length, radius: *radius }, Pose::IDENTITY))
        }
        G::Capsule { radius, length } => {
            Some((ShapeKind::Capsule { half_length: 0.5 * length, radius: *radius }, Pose::IDENTITY))
        }
        G::Mesh { filename, scale } => {
            let scale = scale.as_ref().map_or(DVec3::ONE, |s| DVec3::from_array(s.0));
            let file_name = filename.rsplit('/').next().unwrap_or(filename);
            if let Some(b) = mesh_boxes.iter().find(|b| b.mesh == file_name) {
                let half = DVec3::new(b.size.x, b.size.y, b.size.z) * 0.5;
                let centre = DVec3::new(b.center.x, b.center.y, b.center.z);
                return Some((ShapeKind::Box { half_extents: half }, Pose::from_translation(centre)));
            }
            match mesh_bounds(&resolve_mesh_path(filename, urdf_dir)) {
                Ok((lo, hi)) => {
                    let (lo, hi) = (lo * scale, hi * scale);
                    let half = ((hi - lo) * 0.5).abs().max(DVec3::splat(1e-3));
                    Some((ShapeKind::Box { half_extents: half }, Pose::from_translation((lo + hi) * 0.5)))
                }
                Err(reason) => {
                    let mass = inertial.mass.value;
                    if mass <= 0.0 {
                        warnings.push(format!(
                            "link {link:?}: collision mesh {filename:?} cannot be read ({reason}) and the link has \
                             no mass to size a box: the shape is dropped; list it in mesh_boxes"
                        ));
                        return None;
                    }
                    // The box with the link's principal moments of inertia and mass.
                    let i = &inertial.inertia;
                    let (a, b, c) = (i.ixx, i.iyy, i.izz);
                    let side = |p: f64, q: f64, r: f64| ((6.0 / mass) * (q + r - p)).max(1e-6).sqrt();
                    let half = DVec3::new(side(a, b, c), side(b, a, c), side(c, a, b)) * 0.5;
                    warnings.push(format!(
                        "link {link:?}: collision mesh {filename:?} cannot be read ({reason}): using the box of its \
                         inertia, {:.3} × {:.3} × {:.3} m; list the mesh in mesh_boxes for a better fit",
                        2.0 * half.x,
                        2.0 * half.y,
                        2.0 * half.z
                    ));
                    Some((ShapeKind::Box { half_extents: half }, pose_of(&inertial.origin)))
                }
            }
        }
    }
}

/// `package://pkg/rest` is looked up beside the URDF (as `rest` and as `pkg/rest`); other paths
/// are relative to the URDF's folder.
fn resolve_mesh_path(filename: &str, urdf_dir: &Path) -> PathBuf {
    if let Some(rest) = filename.strip_prefix("package://") {
        let after_package = rest.split_once('/').map_or(rest, |(_, r)| r);
        for candidate in [urdf_dir.join(after_package), urdf_dir.join(rest)] {
            if candidate.is_file() {
                return candidate;
            }
        }
        return urdf_dir.join(after_package);
    }
    let p = Path::new(filename.strip_prefix("file://").unwrap_or(filename));
    if p.is_absolute() { p.to_path_buf() } else { urdf_dir.join(p) }
}

/// Axis-aligned bounds of an STL (binary or ASCII) or OBJ mesh.
pub fn mesh_bounds(path: &Path) -> Result<(DVec3, DVec3), MeshError> {
    let bytes = std::fs::read(path).map_err(|e| MeshError::new(e.to_string()).in_file(path))?;
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let points: Vec<DVec3> = match extension.as_str() {
        "stl" => stl_points(&bytes).map_err(|e| e.in_file(path))?,
        "obj" => {
            let text = String::from_utf8_lossy(&bytes);
            text.lines()
                .filter_map(|l| l.strip_prefix("v "))
                .map(|l| {
                    let v: Vec<f64> = l.split_whitespace().take(3).filter_map(|x| x.parse().ok()).collect();
                    (v.len() == 3)
                        .then(|| DVec3::new(v[0], v[1], v[2]))
                        .ok_or_else(|| MeshError::new("malformed vertex").in_file(path))
                })
                .collect::<Result<_, _>>()?
        }
        other => {
            return Err(
                MeshError::new(format!("unsupported mesh format {other:?} (STL and OBJ are read)")).in_file(path)
            );
        }
    };
    if points.is_empty() {
        return Err(MeshError::new("the mesh has no vertices").in_file(path));
    }
    let lo = points.iter().fold(DVec3::splat(f64::INFINITY), |a, p| a.min(*p));
    let hi = points.iter().fold(DVec3::splat(f64::NEG_INFINITY), |a, p| a.max(*p));
    Ok((lo, hi))
}

fn stl_points(bytes: &[u8]) -> Result<Vec<DVec3>, MeshError> {
    let ascii =
        bytes.starts_with(b"solid") && String::from_utf8_lossy(&bytes[..bytes.len().min(512)]).contains("facet");
    if ascii {
        let text = String::from_utf8_lossy(bytes);
        return text
            .lines()
            .filter_map(|l| l.trim().strip_prefix("vertex "))
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().filter_map(|x| x.parse().ok()).collect();
                (v.len() == 3).then(|| DVec3::new(v[0], v[1], v[2])).ok_or_else(|| MeshError::new("malformed vertex"))
            })
            .collect();
    }
    if bytes.len() < 84 {
        return Err(MeshError::new("truncated STL"));
    }
    let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    if bytes.len() < 84 + 50 * count {
        return Err(MeshError::new("truncated STL"));
    }
    let f = |at: usize| f64::from(f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]));
    let mut points = Vec::with_capacity(3 * count);
    for t in 0..count {
        let base = 84 + 50 * t + 12;
        for v in 0..3 {
            let at = base + 12 * v;
            points.push(DVec3::new(f(at), f(at + 4), f(at + 8)));
        }
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::{matches_glob, without_visuals};

    #[test]
    fn visuals_and_comments_are_removed_and_the_rest_kept() {
        let text = "<robot><link name=\"a\"><visual><material/><material/></visual><!-- <visual> \
            --><collision/></link><visual/><visualization/></robot>";
        assert_eq!(without_visuals(text), "<robot><link name=\"a\"><collision/></link><visualization/></robot>");
    }

    #[test]
    fn globs() {
        assert!(matches_glob("*left_wheel*", "front_left_wheel"));
        assert!(matches_glob("left_wheel", "left_wheel"));
        assert!(!matches_glob("left_wheel", "left_wheel_joint"));
        assert!(matches_glob("*_wheel_joint", "left_wheel_joint"));
        assert!(!matches_glob("*right*", "front_left_wheel"));
    }
}
