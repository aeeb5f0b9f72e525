//! `foxglove.Grid` messages for the fluid fields: cell-centred values on the fluid's square
//! cells, FLOAT32, with the cell size and the origin (the box's lower-left corner) in metres,
//! in the same `world` frame as the scene, so a grid overlays the disks exactly.

use super::scene::{timestamp, FRAME_ID};
use foxglove::messages::{
    packed_element_field::NumericType, Grid, PackedElementField, Pose, Quaternion, Vector2, Vector3,
};

/// Height of the grids below the plane of the disks [m]: the 3D panel draws the disks on top.
pub const GRID_Z: f64 = -1.0e-3;

/// One grid channel: its topic and the names of its fields.
pub struct GridChannel {
    pub topic: &'static str,
    pub fields: &'static [&'static str],
}

/// The fluid channels, in the order of the values handed to [`FluidFields`].
pub const LIQUID: GridChannel = GridChannel {
    topic: "/fluid/liquid_fraction",
    fields: &["liquid_fraction"],
};
pub const PRESSURE: GridChannel = GridChannel {
    topic: "/fluid/pressure",
    fields: &["pressure"],
};
pub const VELOCITY: GridChannel = GridChannel {
    topic: "/fluid/velocity",
    fields: &["u", "v", "speed"],
};
pub const SOLID: GridChannel = GridChannel {
    topic: "/fluid/solid_fraction",
    fields: &["solid_fraction"],
};

/// Cell-centred fluid fields of one frame, each of length `nx * ny`, indexed `j * nx + i`
/// (i along x, j along y), on square cells of side `h` whose origin is the box's corner.
pub struct FluidFields<'a> {
    pub nx: usize,
    pub ny: usize,
    pub h: f64,
    /// φ, the liquid volume fraction (colour function).
    pub liquid_fraction: &'a [f64],
    /// p [Pa].
    pub pressure: &'a [f64],
    /// α, the solid volume fraction.
    pub solid_fraction: &'a [f64],
    /// Cell-centre velocity components [m/s].
    pub u: &'a [f64],
    pub v: &'a [f64],
}

/// A grid of `fields.len()` FLOAT32 values per cell. Every slice must hold `nx * ny` values,
/// indexed `j * nx + i`; rows are written in increasing y, as `foxglove.Grid` expects.
pub fn grid_message(t: f64, nx: usize, ny: usize, h: f64, fields: &[(&str, &[f64])]) -> Grid {
    let n = nx * ny;
    for (name, values) in fields {
        assert_eq!(
            values.len(),
            n,
            "grid field {name}: {} values for {nx} x {ny} cells",
            values.len()
        );
    }
    let cell_stride = 4 * fields.len();
    let mut data = Vec::with_capacity(n * cell_stride);
    for k in 0..n {
        for (_, values) in fields {
            data.extend_from_slice(&(values[k] as f32).to_le_bytes());
        }
    }
    Grid {
        timestamp: Some(timestamp(t)),
        frame_id: FRAME_ID.to_string(),
        pose: Some(Pose {
            position: Some(Vector3 {
                x: 0.0,
                y: 0.0,
                z: GRID_Z,
            }),
            orientation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        }),
        column_count: nx as u32,
        cell_size: Some(Vector2 { x: h, y: h }),
        row_stride: (nx * cell_stride) as u32,
        cell_stride: cell_stride as u32,
        fields: fields
            .iter()
            .enumerate()
            .map(|(k, (name, _))| PackedElementField {
                name: name.to_string(),
                offset: (4 * k) as u32,
                r#type: NumericType::Float32 as i32,
            })
            .collect(),
        data: data.into(),
    }
}

/// The four fluid grids of one frame, in the order LIQUID, PRESSURE, VELOCITY, SOLID.
pub fn fluid_grids(t: f64, f: &FluidFields) -> [Grid; 4] {
    let speed: Vec<f64> = f.u.iter().zip(f.v).map(|(u, v)| u.hypot(*v)).collect();
    let (nx, ny, h) = (f.nx, f.ny, f.h);
    [
        grid_message(t, nx, ny, h, &[(LIQUID.fields[0], f.liquid_fraction)]),
        grid_message(t, nx, ny, h, &[(PRESSURE.fields[0], f.pressure)]),
        grid_message(
            t,
            nx,
            ny,
            h,
            &[
                (VELOCITY.fields[0], f.u),
                (VELOCITY.fields[1], f.v),
                (VELOCITY.fields[2], &speed),
            ],
        ),
        grid_message(t, nx, ny, h, &[(SOLID.fields[0], f.solid_fraction)]),
    ]
}

/// Reads field `name` of a grid back as `f64`s, indexed `j * nx + i` (the picture tool and the
/// tests use it). `None` if the grid has no such FLOAT32 field or its sizes do not add up.
pub fn read_field(grid: &Grid, name: &str) -> Option<(usize, usize, Vec<f64>)> {
    let field = grid.fields.iter().find(|f| f.name == name)?;
    if field.r#type != NumericType::Float32 as i32 {
        return None;
    }
    let nx = grid.column_count as usize;
    let (rs, cs, off) = (
        grid.row_stride as usize,
        grid.cell_stride as usize,
        field.offset as usize,
    );
    if nx == 0 || rs < nx * cs || off + 4 > cs || grid.data.len() % rs != 0 {
        return None;
    }
    let ny = grid.data.len() / rs;
    let mut out = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let b = j * rs + i * cs + off;
            let bytes: [u8; 4] = grid.data[b..b + 4].try_into().ok()?;
            out.push(f32::from_le_bytes(bytes) as f64);
        }
    }
    Some((nx, ny, out))
}
