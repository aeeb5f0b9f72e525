//! The `/metrics` channel: one message per frame of scalar diagnostics for Foxglove's Plot
//! panel (`/metrics.kinetic_energy`, `/metrics.particles[0].displacement`, ...).
//!
//! Fluid quantities are `Option`s, encoded as proto3 `optional` fields: absent (not 0) when
//! the case has no fluid, so a plot shows no line rather than a false zero.

use crate::output::View;
use crate::summary::Frame;

pub const TOPIC: &str = "/metrics";

/// Per frame. Units SI, per unit depth.
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct Metrics {
    /// Simulation time [s] (also the log time and the scene's timestamps).
    pub t: f64,
    /// The step that led to this frame [s].
    pub dt: f64,
    /// Fluid + particles [J/m].
    pub kinetic_energy: f64,
    /// Σ φ (1 − α) ΔV [m²].
    pub liquid_volume: Option<f64>,
    /// (V − V₀)/V₀, V₀ = the liquid volume of the first frame.
    pub liquid_volume_error: Option<f64>,
    /// Surge front: largest x reached by the liquid [m].
    pub front_x: Option<f64>,
    /// Largest fluid speed [m/s].
    pub max_speed: Option<f64>,
    pub particles: Vec<ParticleMetrics>,
    /// Largest speed in a liquid cell, φ > ½ [m/s] (last: the field numbers before it stay).
    pub max_liquid_speed: Option<f64>,
    /// Liquid in and out through the sides since t = 0 [m²] (a side that is not a wall).
    pub liquid_in: Option<f64>,
    pub liquid_out: Option<f64>,
    /// The filter (a case with feeds or a `[filter]`; the summary's `filtration`).
    pub fed: Option<u32>,
    pub skipped: Option<u32>,
    pub in_box: Option<u32>,
    pub captured: Option<u32>,
    pub passed: Option<u32>,
    pub capture_efficiency: Option<f64>,
    /// Cut size [m].
    pub d50: Option<f64>,
    /// Through the filter plane [m²/s].
    pub liquid_flux: Option<f64>,
    /// Across the filter [Pa].
    pub pressure_drop: Option<f64>,
    /// Captured solid area [m²] and the cake's upstream extent [m].
    pub cake_solid_area: Option<f64>,
    pub cake_extent: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct ParticleMetrics {
    /// Index in the case file's `[[particles]]`, the same as the scene's `particle/<id>`.
    pub id: u32,
    /// "trapping" or "moving".
    pub kind: String,
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub angle: f64,
    pub omega: f64,
    /// Centre minus anchor [m] (trapping particles only).
    pub dx: Option<f64>,
    pub dy: Option<f64>,
    /// Distance from the anchor, r [m] (trapping particles only).
    pub displacement: Option<f64>,
    /// Eq. 4 fluid force [N/m] (when the case has a fluid).
    pub fx: Option<f64>,
    pub fy: Option<f64>,
    /// [m] (fed particles are not in the case file).
    pub diameter: f64,
}

/// The metrics of `frame`; `v0` is the first frame's liquid volume.
pub fn metrics(view: &View, frame: &Frame, v0: Option<f64>) -> Metrics {
    let liquid_volume_error = match (frame.liquid_volume, v0) {
        (Some(v), Some(v0)) if v0 != 0.0 => Some((v - v0) / v0),
        _ => None,
    };
    let filtration = frame.filtration.as_ref();
    let store = view.particles;
    let particles = frame
        .particles
        .iter()
        .filter_map(|p| Some((p, store?.props(store?.slot_of(p.id)?))))
        .map(|(p, spec)| {
            let d = spec.anchor().map(|[ax, ay]| [p.x - ax, p.y - ay]);
            ParticleMetrics {
                id: p.id as u32,
                kind: spec.kind.name().to_string(),
                x: p.x,
                y: p.y,
                vx: p.vx,
                vy: p.vy,
                angle: p.angle,
                omega: p.omega,
                dx: d.map(|d| d[0]),
                dy: d.map(|d| d[1]),
                displacement: d.map(|d| d[0].hypot(d[1])),
                fx: p.fx,
                fy: p.fy,
                diameter: spec.diameter,
            }
        })
        .collect();
    Metrics {
        t: frame.t,
        dt: frame.dt,
        kinetic_energy: frame.kinetic_energy,
        liquid_volume: frame.liquid_volume,
        liquid_volume_error,
        front_x: frame.front_x,
        max_speed: frame.max_speed,
        particles,
        max_liquid_speed: frame.max_liquid_speed,
        liquid_in: frame.liquid_in,
        liquid_out: frame.liquid_out,
        fed: filtration.map(|f| f.fed as u32),
        skipped: filtration.map(|f| f.skipped as u32),
        in_box: filtration.map(|f| f.in_box as u32),
        captured: filtration.map(|f| f.captured as u32),
        passed: filtration.map(|f| f.passed as u32),
        capture_efficiency: filtration.and_then(|f| f.capture_efficiency),
        d50: filtration.and_then(|f| f.d50),
        liquid_flux: filtration.and_then(|f| f.liquid_flux),
        pressure_drop: filtration.and_then(|f| f.pressure_drop),
        cake_solid_area: filtration.map(|f| f.cake.solid_area),
        cake_extent: filtration.map(|f| f.cake.extent),
    }
}

/// The `/metrics` message as a reader sees it: a prost mirror of [`Metrics`] (field numbers
/// are the declaration order, as `foxglove::Encode` assigns them; a unit test checks the
/// mirror against the schema). Used by the picture tool and the tests to decode.
pub mod decoded {
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct Metrics {
        #[prost(double, tag = "1")]
        pub t: f64,
        #[prost(double, tag = "2")]
        pub dt: f64,
        #[prost(double, tag = "3")]
        pub kinetic_energy: f64,
        #[prost(double, optional, tag = "4")]
        pub liquid_volume: Option<f64>,
        #[prost(double, optional, tag = "5")]
        pub liquid_volume_error: Option<f64>,
        #[prost(double, optional, tag = "6")]
        pub front_x: Option<f64>,
        #[prost(double, optional, tag = "7")]
        pub max_speed: Option<f64>,
        #[prost(message, repeated, tag = "8")]
        pub particles: Vec<ParticleMetrics>,
        #[prost(double, optional, tag = "9")]
        pub max_liquid_speed: Option<f64>,
        #[prost(double, optional, tag = "10")]
        pub liquid_in: Option<f64>,
        #[prost(double, optional, tag = "11")]
        pub liquid_out: Option<f64>,
        #[prost(uint32, optional, tag = "12")]
        pub fed: Option<u32>,
        #[prost(uint32, optional, tag = "13")]
        pub skipped: Option<u32>,
        #[prost(uint32, optional, tag = "14")]
        pub in_box: Option<u32>,
        #[prost(uint32, optional, tag = "15")]
        pub captured: Option<u32>,
        #[prost(uint32, optional, tag = "16")]
        pub passed: Option<u32>,
        #[prost(double, optional, tag = "17")]
        pub capture_efficiency: Option<f64>,
        #[prost(double, optional, tag = "18")]
        pub d50: Option<f64>,
        #[prost(double, optional, tag = "19")]
        pub liquid_flux: Option<f64>,
        #[prost(double, optional, tag = "20")]
        pub pressure_drop: Option<f64>,
        #[prost(double, optional, tag = "21")]
        pub cake_solid_area: Option<f64>,
        #[prost(double, optional, tag = "22")]
        pub cake_extent: Option<f64>,
    }

    #[derive(Clone, PartialEq, prost::Message)]
    pub struct ParticleMetrics {
        #[prost(uint32, tag = "1")]
        pub id: u32,
        #[prost(string, tag = "2")]
        pub kind: String,
        #[prost(double, tag = "3")]
        pub x: f64,
        #[prost(double, tag = "4")]
        pub y: f64,
        #[prost(double, tag = "5")]
        pub vx: f64,
        #[prost(double, tag = "6")]
        pub vy: f64,
        #[prost(double, tag = "7")]
        pub angle: f64,
        #[prost(double, tag = "8")]
        pub omega: f64,
        #[prost(double, optional, tag = "9")]
        pub dx: Option<f64>,
        #[prost(double, optional, tag = "10")]
        pub dy: Option<f64>,
        #[prost(double, optional, tag = "11")]
        pub displacement: Option<f64>,
        #[prost(double, optional, tag = "12")]
        pub fx: Option<f64>,
        #[prost(double, optional, tag = "13")]
        pub fy: Option<f64>,
        #[prost(double, tag = "14")]
        pub diameter: f64,
    }

    /// Decodes one `/metrics` message.
    pub fn decode(data: &[u8]) -> Result<Metrics, prost::DecodeError> {
        <Metrics as prost::Message>::decode(data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use foxglove::Encode;
    use prost::Message;
    use prost_types::field_descriptor_proto::Type;

    fn sample(fluid: bool) -> Metrics {
        let f = |v: f64| fluid.then_some(v);
        Metrics {
            t: 0.35,
            dt: 1e-3,
            kinetic_energy: 1.5,
            liquid_volume: f(0.18),
            liquid_volume_error: f(-2e-4),
            front_x: f(0.8),
            max_speed: f(2.5),
            particles: vec![ParticleMetrics {
                id: 3,
                kind: "trapping".into(),
                x: 0.6,
                y: 0.5,
                vx: -0.1,
                vy: 0.0,
                angle: 0.2,
                omega: 0.0,
                dx: Some(0.1),
                dy: Some(0.0),
                displacement: Some(0.1),
                fx: f(0.0), // an explicit zero must survive as Some(0.0)
                fy: f(-3.0),
                diameter: 0.1,
            }],
            max_liquid_speed: f(1.5),
            liquid_in: f(0.25),
            liquid_out: f(0.125),
            fed: fluid.then_some(12),
            skipped: fluid.then_some(0), // an explicit zero count must survive too
            in_box: fluid.then_some(9),
            captured: fluid.then_some(5),
            passed: fluid.then_some(2),
            capture_efficiency: f(5.0 / 7.0),
            d50: f(0.012),
            liquid_flux: f(0.015),
            pressure_drop: f(420.0),
            cake_solid_area: f(1.5e-3),
            cake_extent: f(0.03),
        }
    }

    #[test]
    fn mirror_decodes_what_the_derive_encodes() {
        for fluid in [false, true] {
            let m = sample(fluid);
            let mut buf = Vec::new();
            m.encode(&mut buf).unwrap();
            let d = decoded::decode(&buf).unwrap();
            assert_eq!(d.t, m.t);
            assert_eq!(d.kinetic_energy, m.kinetic_energy);
            assert_eq!(d.liquid_volume, m.liquid_volume);
            assert_eq!(d.liquid_volume_error, m.liquid_volume_error);
            assert_eq!(d.front_x, m.front_x);
            assert_eq!(d.max_speed, m.max_speed);
            assert_eq!(d.max_liquid_speed, m.max_liquid_speed);
            assert_eq!((d.liquid_in, d.liquid_out), (m.liquid_in, m.liquid_out));
            assert_eq!(
                (d.fed, d.skipped, d.in_box, d.captured, d.passed),
                (m.fed, m.skipped, m.in_box, m.captured, m.passed)
            );
            assert_eq!(
                (d.capture_efficiency, d.d50, d.liquid_flux, d.pressure_drop),
                (m.capture_efficiency, m.d50, m.liquid_flux, m.pressure_drop)
            );
            assert_eq!(
                (d.cake_solid_area, d.cake_extent),
                (m.cake_solid_area, m.cake_extent)
            );
            let (p, q) = (&d.particles[0], &m.particles[0]);
            assert_eq!(
                (p.id, p.kind.as_str(), p.x, p.y, p.vx, p.angle),
                (q.id, q.kind.as_str(), q.x, q.y, q.vx, q.angle)
            );
            assert_eq!(
                (p.dx, p.dy, p.displacement, p.fx, p.fy, p.diameter),
                (q.dx, q.dy, q.displacement, q.fx, q.fy, q.diameter)
            );
        }
    }

    #[test]
    fn mirror_matches_the_schema() {
        let schema = Metrics::get_schema().unwrap();
        assert_eq!(schema.encoding, "protobuf");
        let fds = prost_types::FileDescriptorSet::decode(&schema.data[..]).unwrap();
        let mut messages = Vec::new();
        for file in &fds.file {
            for m in &file.message_type {
                messages.push(m.clone());
                messages.extend(m.nested_type.iter().cloned());
            }
        }
        let find = |name: &str| {
            messages
                .iter()
                .find(|m| m.name() == name)
                .unwrap_or_else(|| panic!("{name} not in {}", schema.name))
                .clone()
        };
        let check = |msg: &prost_types::DescriptorProto, expect: &[(&str, Type, bool)]| {
            assert_eq!(msg.field.len(), expect.len(), "{}", msg.name());
            for (k, (name, ty, optional)) in expect.iter().enumerate() {
                let f = msg.field.iter().find(|f| f.name() == *name).unwrap();
                assert_eq!(f.number(), k as i32 + 1, "{name}");
                assert_eq!(f.r#type(), *ty, "{name}");
                assert_eq!(f.proto3_optional(), *optional, "{name}");
            }
        };
        check(
            &find("Metrics"),
            &[
                ("t", Type::Double, false),
                ("dt", Type::Double, false),
                ("kinetic_energy", Type::Double, false),
                ("liquid_volume", Type::Double, true),
                ("liquid_volume_error", Type::Double, true),
                ("front_x", Type::Double, true),
                ("max_speed", Type::Double, true),
                ("particles", Type::Message, false),
                ("max_liquid_speed", Type::Double, true),
                ("liquid_in", Type::Double, true),
                ("liquid_out", Type::Double, true),
                ("fed", Type::Uint32, true),
                ("skipped", Type::Uint32, true),
                ("in_box", Type::Uint32, true),
                ("captured", Type::Uint32, true),
                ("passed", Type::Uint32, true),
                ("capture_efficiency", Type::Double, true),
                ("d50", Type::Double, true),
                ("liquid_flux", Type::Double, true),
                ("pressure_drop", Type::Double, true),
                ("cake_solid_area", Type::Double, true),
                ("cake_extent", Type::Double, true),
            ],
        );
        check(
            &find("ParticleMetrics"),
            &[
                ("id", Type::Uint32, false),
                ("kind", Type::String, false),
                ("x", Type::Double, false),
                ("y", Type::Double, false),
                ("vx", Type::Double, false),
                ("vy", Type::Double, false),
                ("angle", Type::Double, false),
                ("omega", Type::Double, false),
                ("dx", Type::Double, true),
                ("dy", Type::Double, true),
                ("displacement", Type::Double, true),
                ("fx", Type::Double, true),
                ("fy", Type::Double, true),
                ("diameter", Type::Double, false),
            ],
        );
    }
}
