//! VTK XML files for ParaView, written by hand: ImageData (.vti), PolyData of vertices
//! (.vtp) and the time collection (.pvd).
//!
//! Hand-written rather than through a crate on purpose: `vtkio`, the Rust VTK crate, has had
//! no stable release since 0.6.3 (2021; 0.7 is only release candidates), and the three
//! serial XML formats need no more than the few tags below. Arrays go in one raw
//! `<AppendedData>` block (`header_type="UInt64"`: each array is its byte length as a
//! little-endian u64, then its values, little-endian), which VTK reads back bit-exactly.
//! Kitware/VTK, Documentation/docs/vtk_file_formats/vtkxml_file_format.md.

use std::fmt::Write as _;
use std::path::Path;

/// The values of one data array.
pub enum Values<'a> {
    F32(&'a [f32]),
    F64(&'a [f64]),
    I32(&'a [i32]),
    U32(&'a [u32]),
    I64(&'a [i64]),
}

/// A named array of `components` values per tuple (point or cell), tuples one after another.
pub struct DataArray<'a> {
    pub name: &'a str,
    pub components: usize,
    pub values: Values<'a>,
}

impl Values<'_> {
    fn vtk_type(&self) -> &'static str {
        match self {
            Values::F32(_) => "Float32",
            Values::F64(_) => "Float64",
            Values::I32(_) => "Int32",
            Values::U32(_) => "UInt32",
            Values::I64(_) => "Int64",
        }
    }

    fn len(&self) -> usize {
        match self {
            Values::F32(v) => v.len(),
            Values::F64(v) => v.len(),
            Values::I32(v) => v.len(),
            Values::U32(v) => v.len(),
            Values::I64(v) => v.len(),
        }
    }

    fn append_to(&self, out: &mut Vec<u8>) {
        macro_rules! put {
            ($v:expr) => {
                for x in $v.iter() {
                    out.extend_from_slice(&x.to_le_bytes());
                }
            };
        }
        match self {
            Values::F32(v) => put!(v),
            Values::F64(v) => put!(v),
            Values::I32(v) => put!(v),
            Values::U32(v) => put!(v),
            Values::I64(v) => put!(v),
        }
    }
}

/// A file under construction: the XML and its appended block.
struct File {
    xml: String,
    data: Vec<u8>,
}

impl File {
    fn new(kind: &str) -> File {
        let mut xml = String::from("<?xml version=\"1.0\"?>\n");
        let _ = writeln!(
            xml,
            "<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" \
             header_type=\"UInt64\">"
        );
        File {
            xml,
            data: Vec::new(),
        }
    }

    /// A `<DataArray>` tag pointing into the appended block, and its bytes there.
    fn array(&mut self, indent: &str, a: &DataArray) {
        let _ = writeln!(
            self.xml,
            "{indent}<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" \
             format=\"appended\" offset=\"{}\"/>",
            a.values.vtk_type(),
            a.name,
            a.components,
            self.data.len()
        );
        let start = self.data.len();
        self.data.extend_from_slice(&0u64.to_le_bytes());
        a.values.append_to(&mut self.data);
        let bytes = (self.data.len() - start - 8) as u64;
        self.data[start..start + 8].copy_from_slice(&bytes.to_le_bytes());
    }

    fn finish(mut self, kind: &str) -> Vec<u8> {
        let _ = writeln!(self.xml, "  </{kind}>");
        self.xml.push_str("  <AppendedData encoding=\"raw\">\n   _");
        let mut out = self.xml.into_bytes();
        out.extend_from_slice(&self.data);
        out.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
        out
    }
}

fn check(a: &DataArray, tuples: usize) {
    assert_eq!(
        a.values.len(),
        a.components * tuples,
        "array {}: {} values for {tuples} tuples of {}",
        a.name,
        a.values.len(),
        a.components
    );
}

/// The attributes naming the arrays ParaView shows first: the first scalar and the first
/// 3-vector.
fn active(arrays: &[DataArray]) -> String {
    let mut out = String::new();
    for (attribute, components) in [("Scalars", 1), ("Vectors", 3)] {
        if let Some(a) = arrays.iter().find(|a| a.components == components) {
            let _ = write!(out, " {attribute}=\"{}\"", a.name);
        }
    }
    out
}

/// ImageData of `nx` × `ny` × 1 cells of `spacing` from `origin`, with `cells` in
/// `<CellData>` (x fastest, then y).
pub fn image_data(
    origin: [f64; 3],
    spacing: [f64; 3],
    nx: usize,
    ny: usize,
    cells: &[DataArray],
) -> Vec<u8> {
    let mut f = File::new("ImageData");
    let extent = format!("0 {nx} 0 {ny} 0 0");
    let [ox, oy, oz] = origin;
    let [sx, sy, sz] = spacing;
    let _ = writeln!(
        f.xml,
        "  <ImageData WholeExtent=\"{extent}\" Origin=\"{ox} {oy} {oz}\" \
         Spacing=\"{sx} {sy} {sz}\">\n    <Piece Extent=\"{extent}\">\n      <CellData{}>",
        active(cells)
    );
    for a in cells {
        check(a, nx * ny);
        f.array("        ", a);
    }
    f.xml.push_str("      </CellData>\n    </Piece>\n");
    f.finish("ImageData")
}

/// PolyData of `points` (x, y, z each), one vertex cell per point, with `point_data`.
pub fn vertices(points: &[f64], point_data: &[DataArray]) -> Vec<u8> {
    assert_eq!(points.len() % 3, 0);
    let n = points.len() / 3;
    let mut f = File::new("PolyData");
    let _ = writeln!(
        f.xml,
        "  <PolyData>\n    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" \
         NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n      <PointData>"
    );
    for a in point_data {
        check(a, n);
        f.array("        ", a);
    }
    f.xml.push_str("      </PointData>\n      <Points>\n");
    f.array(
        "        ",
        &DataArray {
            name: "Points",
            components: 3,
            values: Values::F64(points),
        },
    );
    f.xml.push_str("      </Points>\n      <Verts>\n");
    // cell k is point k; offsets are each cell's end
    let connectivity: Vec<i64> = (0..n as i64).collect();
    let offsets: Vec<i64> = (1..=n as i64).collect();
    for (name, v) in [("connectivity", &connectivity), ("offsets", &offsets)] {
        f.array(
            "        ",
            &DataArray {
                name,
                components: 1,
                values: Values::I64(v),
            },
        );
    }
    f.xml.push_str("      </Verts>\n    </Piece>\n");
    f.finish("PolyData")
}

/// A .pvd collection: (time [s], file name relative to the .pvd) per data set.
pub fn collection(entries: &[(f64, String)]) -> Vec<u8> {
    let mut xml = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, file) in entries {
        // `{}` of an f64 is its shortest exact decimal: the time reads back bit-identical.
        let _ = writeln!(
            xml,
            "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{}\"/>",
            escape(file)
        );
    }
    xml.push_str("  </Collection>\n</VTKFile>\n");
    xml.into_bytes()
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes `bytes` to a temporary file beside `path`, then renames it to `path`: a reader (or
/// an interrupted export) never sees a partly written file under the final name.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
