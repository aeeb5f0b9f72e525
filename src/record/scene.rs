//! The `/scene` channel: the box, each particle as a flat disk coloured by kind, and each
//! trapping particle's anchor and spring. Entity ids are stable across frames
//! (`particle/<id>`, `spring/<id>`); a particle that left the run is deleted.

use crate::output::View;
use crate::scene::{Kind, Side, SideCondition};
use crate::summary::Frame;
use foxglove::messages::{
    Color, CylinderPrimitive, LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneEntityDeletion, SceneUpdate, Timestamp, Vector3,
};

pub const FRAME_ID: &str = "world";

pub(crate) fn timestamp(t: f64) -> Timestamp {
    let ns = super::sim_nanos(t);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn pose(x: f64, y: f64, angle: f64) -> Pose {
    let h = 0.5 * angle;
    Pose {
        position: Some(Vector3 { x, y, z: 0.0 }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: h.sin(),
            w: h.cos(),
        }),
    }
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

pub fn kind_color(kind: Kind) -> Color {
    match kind {
        Kind::Trapping => color(0.55, 0.55, 0.55, 1.0),
        Kind::Moving => color(0.85, 0.1, 0.1, 1.0),
    }
}

fn point(x: f64, y: f64) -> Point3 {
    Point3 { x, y, z: 0.0 }
}

fn entity(id: String, t: f64) -> SceneEntity {
    SceneEntity {
        timestamp: Some(timestamp(t)),
        frame_id: FRAME_ID.to_string(),
        id,
        ..Default::default()
    }
}

fn line(kind: i32, points: Vec<Point3>, thickness: f64, c: Color) -> LinePrimitive {
    LinePrimitive {
        r#type: kind,
        pose: Some(pose(0.0, 0.0, 0.0)),
        thickness,
        scale_invariant: true,
        points,
        color: Some(c),
        ..Default::default()
    }
}

/// The scene of `frame`; `departed` are the ids of the particles that left the run since
/// the last frame (their entities are deleted).
/// The box: walls black, open sides light blue, inflow spans green (and an open side's
/// reservoir level as a blue tick outside it).
fn box_entity(view: &View, t: f64, w: f64, h: f64) -> SceneEntity {
    let mut e = entity("box".into(), t);
    let black = color(0.0, 0.0, 0.0, 1.0);
    let sides = view.scene.fluid.as_ref().map(|f| f.boundaries);
    let Some(sides) = sides.filter(|s| s.iter().any(|c| *c != SideCondition::Wall)) else {
        let corners = vec![point(0.0, 0.0), point(w, 0.0), point(w, h), point(0.0, h)];
        e.lines.push(line(1, corners, 2.0, black));
        return e;
    };
    for side in Side::ALL {
        // the side from its lower or left end, as a point at distance s along it
        let at = |s: f64| match side {
            Side::Bottom => point(s, 0.0),
            Side::Top => point(s, h),
            Side::Left => point(0.0, s),
            Side::Right => point(w, s),
        };
        let length = if matches!(side, Side::Bottom | Side::Top) {
            w
        } else {
            h
        };
        let segment = |a: f64, b: f64, c: Color| line(0, vec![at(a), at(b)], 2.0, c);
        match sides[side as usize] {
            SideCondition::Wall => e.lines.push(segment(0.0, length, black)),
            SideCondition::Inflow { span, .. } => {
                e.lines.push(segment(0.0, span[0], black));
                e.lines
                    .push(segment(span[0], span[1], color(0.1, 0.7, 0.2, 1.0)));
                e.lines.push(segment(span[1], length, black));
            }
            SideCondition::Open => e.lines.push(segment(0.0, length, OPEN)),
            SideCondition::Reservoir { level } => {
                e.lines.push(segment(0.0, length, OPEN));
                let (inside, outside) = match side {
                    Side::Left => (0.0, -0.03 * w),
                    _ => (w, 1.03 * w),
                };
                let tick = vec![point(inside, level), point(outside, level)];
                e.lines.push(line(0, tick, 2.0, color(0.1, 0.3, 0.9, 1.0)));
            }
        }
    }
    e
}

/// An open side's colour in the scene.
const OPEN: Color = Color {
    r: 0.45,
    g: 0.75,
    b: 1.0,
    a: 1.0,
};

pub fn scene_update(view: &View, frame: &Frame, departed: &[usize]) -> SceneUpdate {
    let [w, h] = view.scene.size;
    let mut entities = Vec::with_capacity(1 + 2 * frame.particles.len());
    entities.push(box_entity(view, frame.t, w, h));
    let store = view.particles;
    for p in &frame.particles {
        let Some(spec) = store.and_then(|s| Some(s.props(s.slot_of(p.id)?))) else {
            continue;
        };
        let mut e = entity(format!("particle/{}", p.id), frame.t);
        e.cylinders.push(CylinderPrimitive {
            pose: Some(pose(p.x, p.y, p.angle)),
            size: Some(Vector3 {
                x: spec.diameter,
                y: spec.diameter,
                z: 0.01 * spec.diameter,
            }),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(kind_color(spec.kind)),
        });
        // A radius line shows the rotation.
        let (c, s) = (p.angle.cos(), p.angle.sin());
        let r = 0.5 * spec.diameter;
        e.lines.push(line(
            0,
            vec![point(p.x, p.y), point(p.x + r * c, p.y + r * s)],
            1.0,
            color(0.1, 0.1, 0.1, 1.0),
        ));
        entities.push(e);
        if let Some([ax, ay]) = spec.anchor() {
            let mut a = entity(format!("spring/{}", p.id), frame.t);
            a.lines.push(line(
                0,
                vec![point(ax, ay), point(p.x, p.y)],
                1.5,
                color(0.0, 0.0, 0.0, 1.0),
            ));
            a.cylinders.push(CylinderPrimitive {
                pose: Some(pose(ax, ay, 0.0)),
                size: Some(Vector3 {
                    x: 0.2 * spec.diameter,
                    y: 0.2 * spec.diameter,
                    z: 0.02 * spec.diameter,
                }),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(color(0.0, 0.0, 0.0, 1.0)),
            });
            entities.push(a);
        }
    }
    let tethered = |id: usize| {
        store.is_some_and(|s| {
            s.records()
                .get(id)
                .is_some_and(|r| r.props.tether.is_some())
        })
    };
    let deletions = departed
        .iter()
        .flat_map(|&id| {
            let spring = tethered(id).then(|| format!("spring/{id}"));
            std::iter::once(format!("particle/{id}")).chain(spring)
        })
        .map(|id| SceneEntityDeletion {
            timestamp: Some(timestamp(frame.t)),
            r#type: 0, // MATCHING_ID
            id,
        })
        .collect();
    SceneUpdate {
        deletions,
        entities,
    }
}
