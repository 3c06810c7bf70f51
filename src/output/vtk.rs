//! VTK XML unstructured grids (`.vtu`, ASCII) of triangle surfaces with point and cell data,
//! for ParaView; and a reader for the files written here (used by the tests).
//!
//! The layout is VTK's: `Points` (Float64 × 3), `Cells` (`connectivity`, `offsets`, `types`;
//! every cell a triangle, VTK type 5), then `PointData` and `CellData` arrays. A `.pvd`
//! collection lists several `.vtu` files as a time series.

use super::atomic::write_atomic;
use super::OutputError;
use std::fmt::Write as _;
use std::path::Path;

/// VTK's cell type of a linear triangle.
pub const VTK_TRIANGLE: u8 = 5;

/// A triangle surface with data arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UnstructuredGrid {
    pub points: Vec<[f64; 3]>,
    /// Corner indices into `points`.
    pub triangles: Vec<[usize; 3]>,
    /// One tuple per point.
    pub point_data: Vec<DataArray>,
    /// One tuple per triangle.
    pub cell_data: Vec<DataArray>,
}

/// A named array of `components`-tuples.
#[derive(Clone, Debug, PartialEq)]
pub struct DataArray {
    pub name: String,
    pub components: usize,
    pub values: Values,
}

/// The values of a [`DataArray`], tuples stored one after the other.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    Float64(Vec<f64>),
    Int32(Vec<i32>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::Float64(v) => v.len(),
            Values::Int32(v) => v.len(),
        }
    }

    fn type_name(&self) -> &'static str {
        match self {
            Values::Float64(_) => "Float64",
            Values::Int32(_) => "Int32",
        }
    }
}

impl DataArray {
    /// A scalar (one component) Float64 array.
    pub fn scalars(name: impl Into<String>, values: Vec<f64>) -> DataArray {
        DataArray {
            name: name.into(),
            components: 1,
            values: Values::Float64(values),
        }
    }

    /// A 3-component Float64 array.
    pub fn vectors(name: impl Into<String>, values: &[[f64; 3]]) -> DataArray {
        DataArray {
            name: name.into(),
            components: 3,
            values: Values::Float64(values.iter().flatten().copied().collect()),
        }
    }

    /// A scalar Int32 array.
    pub fn integers(name: impl Into<String>, values: Vec<i32>) -> DataArray {
        DataArray {
            name: name.into(),
            components: 1,
            values: Values::Int32(values),
        }
    }
}

/// The `.vtu` text of `grid`; an error when an index or an array length does not fit.
pub fn vtu_string(grid: &UnstructuredGrid) -> Result<String, String> {
    let (n_points, n_cells) = (grid.points.len(), grid.triangles.len());
    if let Some((k, t)) = grid
        .triangles
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&i| i >= n_points))
    {
        return Err(format!(
            "triangle {k} {t:?} refers past the {n_points} points"
        ));
    }
    for (arrays, count, what) in [
        (&grid.point_data, n_points, "point"),
        (&grid.cell_data, n_cells, "cell"),
    ] {
        for a in arrays {
            if a.components == 0 || a.values.len() != a.components * count {
                return Err(format!(
                    "{what} array '{}' has {} values, expected {} × {count}",
                    a.name,
                    a.values.len(),
                    a.components
                ));
            }
        }
    }
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n",
    );
    s.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n_points}\" NumberOfCells=\"{n_cells}\">"
    );
    s.push_str("      <Points>\n");
    let coords: Vec<f64> = grid.points.iter().flatten().copied().collect();
    write_array(&mut s, "Float64", None, 3, &float_text(&coords, 3));
    s.push_str("      </Points>\n");
    s.push_str("      <Cells>\n");
    let connectivity: Vec<String> = grid
        .triangles
        .iter()
        .map(|t| format!("{} {} {}", t[0], t[1], t[2]))
        .collect();
    write_array(&mut s, "Int64", Some("connectivity"), 1, &connectivity);
    let offsets: Vec<String> = (1..=n_cells).map(|k| (3 * k).to_string()).collect();
    write_array(&mut s, "Int64", Some("offsets"), 1, &rows(&offsets, 12));
    let types = vec![VTK_TRIANGLE.to_string(); n_cells];
    write_array(&mut s, "UInt8", Some("types"), 1, &rows(&types, 24));
    s.push_str("      </Cells>\n");
    for (tag, arrays) in [
        ("PointData", &grid.point_data),
        ("CellData", &grid.cell_data),
    ] {
        let _ = writeln!(s, "      <{tag}>");
        for a in arrays.iter() {
            let lines = match &a.values {
                Values::Float64(v) => float_text(v, a.components),
                Values::Int32(v) => rows(&v.iter().map(|x| x.to_string()).collect::<Vec<_>>(), 24),
            };
            write_array(
                &mut s,
                a.values.type_name(),
                Some(&a.name),
                a.components,
                &lines,
            );
        }
        let _ = writeln!(s, "      </{tag}>");
    }
    s.push_str("    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    Ok(s)
}

/// Writes `grid` as a `.vtu` file atomically.
pub fn write_vtu(path: &Path, grid: &UnstructuredGrid) -> Result<(), OutputError> {
    let text = vtu_string(grid).map_err(|message| OutputError::Data {
        path: path.to_path_buf(),
        message,
    })?;
    write_atomic(path, text.as_bytes())
}

/// The `.pvd` collection text listing `(time in s, file)` entries, file paths relative to
/// the `.pvd` file (ParaView plays them as a time series).
pub fn pvd_string(entries: &[(f64, String)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (time, file) in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{time:?}\" group=\"\" part=\"0\" file=\"{}\"/>",
            escape(file)
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

/// Writes a `.pvd` collection atomically (see [`pvd_string`]).
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> Result<(), OutputError> {
    write_atomic(path, pvd_string(entries).as_bytes())
}

fn write_array(s: &mut String, ty: &str, name: Option<&str>, components: usize, lines: &[String]) {
    let _ = write!(s, "        <DataArray type=\"{ty}\"");
    if let Some(name) = name {
        let _ = write!(s, " Name=\"{}\"", escape(name));
    }
    if components != 1 {
        let _ = write!(s, " NumberOfComponents=\"{components}\"");
    }
    s.push_str(" format=\"ascii\">\n");
    for line in lines {
        let _ = writeln!(s, "          {line}");
    }
    s.push_str("        </DataArray>\n");
}

/// One line per tuple; finite values in shortest round-trip form, others as `nan`/`inf`.
fn float_text(values: &[f64], components: usize) -> Vec<String> {
    let text = |v: &f64| {
        if v.is_finite() {
            format!("{v:?}")
        } else if v.is_nan() {
            "nan".to_string()
        } else if *v > 0.0 {
            "inf".to_string()
        } else {
            "-inf".to_string()
        }
    };
    values
        .chunks(components.max(1))
        .map(|c| c.iter().map(text).collect::<Vec<_>>().join(" "))
        .collect()
}

fn rows(items: &[String], per_line: usize) -> Vec<String> {
    items.chunks(per_line).map(|c| c.join(" ")).collect()
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn unescape(text: &str) -> String {
    text.replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

/// Reads a `.vtu` file as written by [`vtu_string`] (ASCII, triangles only), checking the
/// declared counts against the arrays, the offsets (3, 6, 9, ...) and the cell types (5).
pub fn parse_vtu(text: &str) -> Result<UnstructuredGrid, String> {
    let piece = element(text, "Piece").ok_or("no <Piece> element")?;
    let count = |name: &str| -> Result<usize, String> {
        attribute(piece.0, name)
            .ok_or(format!("<Piece> lacks {name}"))?
            .parse()
            .map_err(|e| format!("<Piece> {name}: {e}"))
    };
    let (n_points, n_cells) = (count("NumberOfPoints")?, count("NumberOfCells")?);
    let points_section = element(piece.1, "Points").ok_or("no <Points>")?.1;
    let coords = data_arrays(points_section)?;
    let [(_, 3, Values::Float64(coords))] = coords.as_slice() else {
        return Err("<Points> must hold one Float64 array of 3 components".into());
    };
    if coords.len() != 3 * n_points {
        return Err(format!(
            "{} coordinates for {n_points} points",
            coords.len()
        ));
    }
    let points = coords.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let cells = data_arrays(element(piece.1, "Cells").ok_or("no <Cells>")?.1)?;
    let cell_array = |name: &str| -> Result<Vec<i64>, String> {
        let (_, _, values) = cells
            .iter()
            .find(|(n, _, _)| n.as_deref() == Some(name))
            .ok_or(format!("<Cells> lacks '{name}'"))?;
        match values {
            Values::Float64(v) => Ok(v.iter().map(|&x| x as i64).collect()),
            Values::Int32(v) => Ok(v.iter().map(|&x| x as i64).collect()),
        }
    };
    let connectivity = cell_array("connectivity")?;
    let offsets = cell_array("offsets")?;
    let types = cell_array("types")?;
    if offsets.len() != n_cells || types.len() != n_cells || connectivity.len() != 3 * n_cells {
        return Err(format!(
            "{n_cells} cells, but {} offsets, {} types and {} connectivity entries",
            offsets.len(),
            types.len(),
            connectivity.len()
        ));
    }
    if let Some(k) = (0..n_cells).find(|&k| offsets[k] != 3 * (k as i64 + 1)) {
        return Err(format!(
            "offset {k} is {}, expected {}",
            offsets[k],
            3 * (k + 1)
        ));
    }
    if let Some(k) = types.iter().position(|&t| t != VTK_TRIANGLE as i64) {
        return Err(format!("cell {k} has type {}, expected 5", types[k]));
    }
    let index = |i: i64| -> Result<usize, String> {
        usize::try_from(i)
            .ok()
            .filter(|&i| i < n_points)
            .ok_or(format!("connectivity entry {i} is not a point index"))
    };
    let triangles = connectivity
        .chunks(3)
        .map(|c| Ok([index(c[0])?, index(c[1])?, index(c[2])?]))
        .collect::<Result<Vec<_>, String>>()?;
    let named = |section: Option<(&str, &str)>, count: usize| -> Result<Vec<DataArray>, String> {
        let Some((_, body)) = section else {
            return Ok(Vec::new());
        };
        data_arrays(body)?
            .into_iter()
            .map(|(name, components, values)| {
                let name = name.ok_or("a data array without a Name")?;
                if values.len() != components * count {
                    return Err(format!(
                        "array '{name}' has {} values, expected {components} × {count}",
                        values.len()
                    ));
                }
                Ok(DataArray {
                    name,
                    components,
                    values,
                })
            })
            .collect()
    };
    Ok(UnstructuredGrid {
        points,
        triangles,
        point_data: named(element(piece.1, "PointData"), n_points)?,
        cell_data: named(element(piece.1, "CellData"), n_cells)?,
    })
}

/// The first `<tag ...>...</tag>` in `text`: (the opening tag's attributes, the content).
fn element<'a>(text: &'a str, tag: &str) -> Option<(&'a str, &'a str)> {
    let open = format!("<{tag}");
    let mut from = 0;
    loop {
        let start = from + text[from..].find(&open)?;
        let rest = &text[start + open.len()..];
        // `<Points` must not match `<PointsX`.
        if rest.starts_with([' ', '>', '\n', '/']) {
            let head_end = rest.find('>')?;
            let attrs = &rest[..head_end];
            if attrs.ends_with('/') {
                return Some((attrs, ""));
            }
            let body = &rest[head_end + 1..];
            let end = body.find(&format!("</{tag}>"))?;
            return Some((attrs, &body[..end]));
        }
        from = start + open.len();
    }
}

fn attribute(attrs: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = attrs.find(&key)? + key.len();
    let end = attrs[start..].find('"')?;
    Some(unescape(&attrs[start..start + end]))
}

/// Every `<DataArray>` in `text`: (Name, NumberOfComponents, values).
fn data_arrays(mut text: &str) -> Result<Vec<(Option<String>, usize, Values)>, String> {
    let mut out = Vec::new();
    while let Some((attrs, body)) = element(text, "DataArray") {
        if attribute(attrs, "format").as_deref() != Some("ascii") {
            return Err("only format=\"ascii\" data arrays are read".into());
        }
        let name = attribute(attrs, "Name");
        let components = match attribute(attrs, "NumberOfComponents") {
            Some(c) => c
                .parse()
                .map_err(|e| format!("NumberOfComponents '{c}': {e}"))?,
            None => 1,
        };
        let words = body.split_whitespace();
        let values = match attribute(attrs, "type").as_deref() {
            Some("Float64" | "Float32") => Values::Float64(
                words
                    .map(|w| w.parse().map_err(|e| format!("'{w}': {e}")))
                    .collect::<Result<_, String>>()?,
            ),
            Some("Int32" | "Int64" | "UInt8") => Values::Int32(
                words
                    .map(|w| w.parse().map_err(|e| format!("'{w}': {e}")))
                    .collect::<Result<_, String>>()?,
            ),
            other => return Err(format!("unsupported DataArray type {other:?}")),
        };
        out.push((name, components, values));
        let end = text.find("</DataArray>").ok_or("unclosed <DataArray>")?;
        text = &text[end + "</DataArray>".len()..];
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pvd_lists_the_frames_with_their_times() {
        let text = pvd_string(&[
            (0.5, "frames/frame_0000.vtu".into()),
            (1.0, "a&b.vtu".into()),
        ]);
        assert!(text.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\""));
        assert!(text.contains(
            "<DataSet timestep=\"0.5\" group=\"\" part=\"0\" file=\"frames/frame_0000.vtu\"/>"
        ));
        assert!(text.contains("timestep=\"1.0\"") && text.contains("a&amp;b.vtu"));
        assert!(text.ends_with("</Collection>\n</VTKFile>\n"));
    }

    /// Two triangles of a unit square and one of a second body, with data.
    fn sample() -> UnstructuredGrid {
        UnstructuredGrid {
            points: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.5, 0.5, 2.0],
                [1.5, 0.5, 2.0],
                [0.5, 1.5, 2.0],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3], [4, 5, 6]],
            point_data: vec![
                DataArray::vectors(
                    "traction",
                    &[
                        [0.1, -2.0, 3.0],
                        [1e-9, 0.0, -0.0],
                        [4.0, 5.0, 6.0],
                        [7.0, 8.0, 9.0],
                        [1.0, 1.0, 1.0],
                        [2.0, 2.0, 2.0],
                        [3.0, 3.0, 3.0],
                    ],
                ),
                DataArray::scalars(
                    "traction_magnitude",
                    vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
                ),
            ],
            cell_data: vec![DataArray::integers("body", vec![0, 0, 1])],
        }
    }

    #[test]
    fn vtu_round_trips_counts_connectivity_offsets_and_data() {
        let grid = sample();
        let text = vtu_string(&grid).unwrap();
        assert!(text.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\""));
        assert!(text.contains("<Piece NumberOfPoints=\"7\" NumberOfCells=\"3\">"));
        assert!(text.contains(
            "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n          3 6 9\n"
        ));
        assert!(text.contains(
            "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n          5 5 5\n"
        ));
        assert!(text.contains("          0 1 2\n          0 2 3\n          4 5 6\n"));
        assert_eq!(parse_vtu(&text).unwrap(), grid);
    }

    #[test]
    fn inconsistent_grids_are_rejected() {
        let mut grid = sample();
        grid.triangles.push([0, 1, 7]);
        let e = vtu_string(&grid).unwrap_err();
        assert!(e.contains("refers past the 7 points"), "{e}");
        let mut grid = sample();
        grid.cell_data[0] = DataArray::integers("body", vec![0]);
        let e = vtu_string(&grid).unwrap_err();
        assert!(e.contains("cell array 'body' has 1 values"), "{e}");
    }

    #[test]
    fn the_reader_checks_offsets_and_types() {
        let text = vtu_string(&sample()).unwrap();
        let bad = text.replace("          3 6 9\n", "          3 6 8\n");
        assert_eq!(parse_vtu(&bad).unwrap_err(), "offset 2 is 8, expected 9");
        let bad = text.replace("          5 5 5\n", "          5 9 5\n");
        assert_eq!(
            parse_vtu(&bad).unwrap_err(),
            "cell 1 has type 9, expected 5"
        );
    }

    #[test]
    fn write_vtu_is_atomic_and_names_the_file_on_bad_data() {
        let dir = std::env::temp_dir().join(format!("magswim-vtk-{}", std::process::id()));
        let path = dir.join("surface.vtu");
        write_vtu(&path, &sample()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(parse_vtu(&text).unwrap(), sample());
        let mut bad = sample();
        bad.point_data.pop();
        bad.point_data[0].values = Values::Float64(vec![0.0; 3]);
        let e = write_vtu(&path, &bad).unwrap_err().to_string();
        assert!(e.contains("surface.vtu") && e.contains("'traction'"), "{e}");
        std::fs::remove_dir_all(dir).unwrap();
    }
}
