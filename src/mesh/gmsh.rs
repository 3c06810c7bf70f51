//! Reader for Gmsh MSH files, ASCII versions 4.1 and 2.2, keeping the linear triangles and
//! the physical lines on them (the writer is `gmsh_writer`).
//!
//! * Nodes: coordinates as written (the file's length unit is taken to be mm). Node tags may
//!   be arbitrary and non-contiguous; the mesh keeps only nodes used by a triangle, numbered
//!   compactly in increasing tag order.
//! * Elements: 3-node triangles (type 2) become [`Mesh::triangles`] in file order, with the
//!   file's corner order (Gmsh orients them by the surface parametrisation: call
//!   [`Mesh::orient_outward`] on closed surfaces). Points, lines outside physical groups,
//!   higher-order lines (and, in 2.2 files, volume elements) are skipped; any other surface
//!   element (6-node triangles, quadrangles, …) is an error asking for linear triangles.
//! * Physical surfaces (dimension 2) become [`Mesh::triangle_sets`] named by `$PhysicalNames`,
//!   or `physical-<tag>` when unnamed. In 4.1 files the physical tags of an element are those of
//!   its entity in `$Entities`; in 2.2 files the first element tag, and a triangle that Gmsh
//!   repeats for each further physical group (same nodes, new tag) is kept once, in all its
//!   groups.
//! * Physical lines (dimension 1, 2-node line elements, type 1) become [`Mesh::edge_sets`]
//!   (node pairs in file order and orientation, compact numbering) and [`Mesh::node_sets`]
//!   of the same name (their nodes in order of first appearance, so a polyline written in
//!   order comes back in order). Hinge lines and clamped edges are named this way. A physical
//!   line with a node that no triangle uses is an error naming the group: it could not act
//!   on the shell.
//! * Physical points (dimension 0, 1-node point elements, type 15) become [`Mesh::node_sets`]
//!   too, their nodes in file order: single supported or loaded points (a benchmark's
//!   pinched point). A point that no triangle uses is an error naming the group; a physical
//!   point named like a physical line adds its node to the line's node set.
//! * Other sections (`$Comments`, `$NodeData`, `$Periodic`, …) are skipped.
//!
//! The reader never panics: every malformed input yields a [`MeshError`] naming the file, the
//! line and what was expected. It does not call [`Mesh::check`]; do that before use.

use super::{Mesh, MeshError};
use nalgebra::Vector3;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::str::FromStr;

impl Mesh {
    /// Reads a Gmsh MSH 4.1 or 2.2 ASCII file (see the module notes for what is kept).
    pub fn read_gmsh(path: &Path) -> Result<Mesh, MeshError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|error| MeshError::Io {
            file: file.clone(),
            error,
        })?;
        // A binary file fails on its header (file-type 1) or, at the latest, at its first
        // non-ASCII bytes; a lossy conversion keeps the line numbers for either message.
        let text = String::from_utf8_lossy(&bytes);
        Mesh::from_gmsh_str(&text, &file)
    }

    /// Parses MSH 4.1 or 2.2 ASCII text; `source` names it in error messages (a file name).
    pub fn from_gmsh_str(text: &str, source: &str) -> Result<Mesh, MeshError> {
        Parser::new(text, source).parse()
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Version {
    V22,
    V41,
}

/// A line element of a physical group, as read: nodes by tag.
struct RawLine {
    line: usize,
    tag: u64,
    nodes: [u64; 2],
    /// Index into `Parser::groups`.
    group: usize,
}

/// A point element of a physical group, as read: its node by tag.
struct RawPoint {
    line: usize,
    node: u64,
    /// Index into `Parser::groups`.
    group: usize,
}

/// A triangle as read: nodes by tag, resolved once all sections are read.
struct RawTriangle {
    line: usize,
    tag: u64,
    nodes: [u64; 3],
    /// Index into `Parser::groups` (the physical tags this triangle belongs to).
    group: usize,
}

struct Parser<'a> {
    file: &'a str,
    lines: std::str::Lines<'a>,
    /// 1-based number of the line `rest` belongs to (0 before the first).
    line: usize,
    /// Unread remainder of the current line.
    rest: &'a str,
    /// Section being read, for messages.
    section: String,
    version: Version,
    physical_names: HashMap<(i64, i64), String>,
    /// Physical tags of each surface entity, once `$Entities` was read (4.1).
    surface_groups: Option<HashMap<i64, Vec<i64>>>,
    /// Physical tags of each curve entity, once `$Entities` was read (4.1).
    curve_groups: Option<HashMap<i64, Vec<i64>>>,
    /// Physical tags of each point entity, once `$Entities` was read (4.1).
    point_groups: Option<HashMap<i64, Vec<i64>>>,
    nodes: HashMap<u64, Vector3<f64>>,
    triangles: Vec<RawTriangle>,
    /// First triangle with each sorted node-tag triple (2.2 files repeat elements).
    triangle_index: HashMap<[u64; 3], usize>,
    line_elements: Vec<RawLine>,
    point_elements: Vec<RawPoint>,
    /// Distinct lists of physical tags; index 0 is the empty list.
    groups: Vec<Vec<i64>>,
    group_index: HashMap<Vec<i64>, usize>,
}

type Res<T> = Result<T, MeshError>;

impl<'a> Parser<'a> {
    fn new(text: &'a str, file: &'a str) -> Self {
        Parser {
            file,
            lines: text.lines(),
            line: 0,
            rest: "",
            section: "file".into(),
            version: Version::V41,
            physical_names: HashMap::new(),
            surface_groups: None,
            curve_groups: None,
            point_groups: None,
            nodes: HashMap::new(),
            triangles: Vec::new(),
            triangle_index: HashMap::new(),
            line_elements: Vec::new(),
            point_elements: Vec::new(),
            groups: vec![Vec::new()],
            group_index: HashMap::from([(Vec::new(), 0)]),
        }
    }

    // ----- lexing -----

    fn next_line(&mut self) -> bool {
        match self.lines.next() {
            Some(l) => {
                self.line += 1;
                self.rest = l;
                true
            }
            None => {
                self.rest = "";
                false
            }
        }
    }

    /// Next whitespace-separated token, crossing line ends.
    fn token(&mut self) -> Option<&'a str> {
        loop {
            let t = self.rest.trim_start();
            if !t.is_empty() {
                let end = t.find(char::is_whitespace).unwrap_or(t.len());
                self.rest = &t[end..];
                return Some(&t[..end]);
            }
            if !self.next_line() {
                return None;
            }
        }
    }

    /// The tokens of the rest of the current line or, if that is blank, of the next non-blank
    /// line: one record (element line).
    fn record(&mut self, expected: &str) -> Res<Vec<&'a str>> {
        while self.rest.trim().is_empty() {
            if !self.next_line() {
                return Err(self.truncated(expected));
            }
        }
        let tokens: Vec<&str> = self.rest.split_whitespace().collect();
        self.rest = "";
        if tokens[0].starts_with('$') {
            return Err(self.truncated(expected));
        }
        Ok(tokens)
    }

    // ----- errors -----

    fn truncated(&self, expected: &str) -> MeshError {
        MeshError::GmshTruncated {
            file: self.file.to_string(),
            line: self.line.max(1),
            section: self.section.clone(),
            expected: expected.to_string(),
        }
    }

    fn syntax(&self, expected: impl Into<String>, found: &str) -> MeshError {
        MeshError::GmshSyntax {
            file: self.file.to_string(),
            line: self.line,
            expected: expected.into(),
            found: found.to_string(),
        }
    }

    // ----- typed tokens -----

    /// A token that must be data: end of file or a `$` section marker means the section was cut
    /// short.
    fn data_token(&mut self, expected: &str) -> Res<&'a str> {
        match self.token() {
            Some(t) if !t.starts_with('$') => Ok(t),
            _ => Err(self.truncated(expected)),
        }
    }

    fn parse_as<T: FromStr>(&self, tok: &str, expected: &str, kind: &str) -> Res<T> {
        tok.parse()
            .map_err(|_| self.syntax(format!("{expected} ({kind})"), tok))
    }

    fn count(&mut self, expected: &str) -> Res<usize> {
        let t = self.data_token(expected)?;
        self.parse_as(t, expected, "a non-negative integer")
    }

    fn int(&mut self, expected: &str) -> Res<i64> {
        let t = self.data_token(expected)?;
        self.parse_as(t, expected, "an integer")
    }

    fn node_tag(&mut self, expected: &str) -> Res<u64> {
        let t = self.data_token(expected)?;
        self.parse_as(t, expected, "a positive integer tag")
    }

    fn real(&mut self, expected: &str) -> Res<f64> {
        let t = self.data_token(expected)?;
        let x: f64 = self.parse_as(t, expected, "a finite real number")?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.syntax(format!("{expected} (a finite real number)"), t))
        }
    }

    /// Parses the record tokens `toks[i]` as type `T`.
    fn field<T: FromStr>(&self, toks: &[&str], i: usize, expected: &str, kind: &str) -> Res<T> {
        match toks.get(i) {
            Some(t) => self.parse_as(t, expected, kind),
            None => Err(self.syntax(
                format!("{expected} (record has only {} fields)", toks.len()),
                &toks.join(" "),
            )),
        }
    }

    fn expect_end(&mut self, name: &str) -> Res<()> {
        let end = format!("$End{name}");
        match self.token() {
            Some(t) if t == end => Ok(()),
            Some(t) => {
                Err(self.syntax(format!("{end} (more entries than the counts announce?)"), t))
            }
            None => Err(self.truncated(&end)),
        }
    }

    // ----- sections -----

    fn parse(mut self) -> Res<Mesh> {
        self.header()?;
        while let Some(tok) = self.token() {
            let Some(name) = tok.strip_prefix('$').filter(|n| !n.is_empty()) else {
                return Err(self.syntax("a section header such as $Nodes or $Elements", tok));
            };
            if name.starts_with("End") {
                return Err(self.syntax("a section header (no section is open)", tok));
            }
            self.section = format!("${name}");
            match name {
                "PhysicalNames" => self.physical_names()?,
                "Entities" if self.version == Version::V41 => self.entities()?,
                "Nodes" => match self.version {
                    Version::V41 => self.nodes_41()?,
                    Version::V22 => self.nodes_22()?,
                },
                "Elements" => match self.version {
                    Version::V41 => self.elements_41()?,
                    Version::V22 => self.elements_22()?,
                },
                "MeshFormat" => {
                    return Err(self.syntax("one $MeshFormat section only", tok));
                }
                _ => self.skip_section(name)?,
            }
            self.section = "file".into();
        }
        self.build()
    }

    fn header(&mut self) -> Res<()> {
        match self.token() {
            Some("$MeshFormat") => {}
            Some(t) => {
                return Err(self.syntax("$MeshFormat (the first line of a Gmsh .msh file)", t))
            }
            None => return Err(self.truncated("$MeshFormat (the file is empty)")),
        }
        self.section = "$MeshFormat".into();
        let v = self.data_token("the version number (4.1 or 2.2)")?;
        let version: f64 = self.parse_as(v, "the version number", "4.1 or 2.2")?;
        let file_type = self.data_token("the file type (0 = ASCII)")?;
        if file_type != "0" {
            return match file_type {
                "1" => Err(MeshError::GmshBinary {
                    file: self.file.to_string(),
                    line: self.line,
                }),
                t => Err(self.syntax("file type 0 (ASCII) or 1 (binary)", t)),
            };
        }
        self.version = if version == 4.1 {
            Version::V41
        } else if version == 2.2 {
            Version::V22
        } else {
            return Err(MeshError::GmshVersion {
                file: self.file.to_string(),
                line: self.line,
                found: v.to_string(),
            });
        };
        let _data_size = self.count("the data size (8)")?;
        self.expect_end("MeshFormat")
    }

    fn skip_section(&mut self, name: &str) -> Res<()> {
        let end = format!("$End{name}");
        if self.rest.trim() == end {
            self.rest = "";
            return Ok(());
        }
        loop {
            if !self.next_line() {
                return Err(self.truncated(&end));
            }
            if self.rest.trim() == end {
                self.rest = "";
                return Ok(());
            }
        }
    }

    fn physical_names(&mut self) -> Res<()> {
        let n = self.count("the number of physical names")?;
        for _ in 0..n {
            let dim = self.int("a physical dimension (0 to 3)")?;
            if !(0..=3).contains(&dim) {
                return Err(self.syntax("a physical dimension (0 to 3)", &dim.to_string()));
            }
            let tag = self.int("a physical tag")?;
            let rest = self.rest.trim();
            self.rest = "";
            let name = rest
                .strip_prefix('"')
                .and_then(|r| r.strip_suffix('"'))
                .ok_or_else(|| {
                    self.syntax(
                        "a quoted physical name on the same line, e.g. \"wall\"",
                        rest,
                    )
                })?;
            self.physical_names.insert((dim, tag), name.to_string());
        }
        self.expect_end("PhysicalNames")
    }

    /// Reads `numPhysicalTags physicalTag…`.
    fn physical_tags(&mut self) -> Res<Vec<i64>> {
        let n = self.count("the number of physical tags")?;
        (0..n).map(|_| self.int("a physical tag")).collect()
    }

    fn entities(&mut self) -> Res<()> {
        let counts = [
            self.count("the number of point entities")?,
            self.count("the number of curve entities")?,
            self.count("the number of surface entities")?,
            self.count("the number of volume entities")?,
        ];
        let mut surfaces = HashMap::new();
        let mut curves = HashMap::new();
        let mut points = HashMap::new();
        for _ in 0..counts[0] {
            let tag = self.int("a point entity tag")?;
            for _ in 0..3 {
                self.real("a point coordinate")?;
            }
            points.insert(tag, self.physical_tags()?);
        }
        for (dim, &count) in counts.iter().enumerate().skip(1) {
            for _ in 0..count {
                let tag = self.int("an entity tag")?;
                for _ in 0..6 {
                    self.real("a bounding-box coordinate")?;
                }
                let phys = self.physical_tags()?;
                let nb = self.count("the number of bounding entities")?;
                for _ in 0..nb {
                    self.int("a bounding entity tag")?;
                }
                match dim {
                    1 => curves.insert(tag, phys),
                    2 => surfaces.insert(tag, phys),
                    _ => None,
                };
            }
        }
        self.surface_groups = Some(surfaces);
        self.curve_groups = Some(curves);
        self.point_groups = Some(points);
        self.expect_end("Entities")
    }

    fn add_node(&mut self, tag: u64, p: Vector3<f64>) -> Res<()> {
        if self.nodes.insert(tag, p).is_some() {
            return Err(self.syntax("a node tag not used before", &tag.to_string()));
        }
        Ok(())
    }

    fn nodes_41(&mut self) -> Res<()> {
        let blocks = self.count("the number of node entity blocks")?;
        let total = self.count("the number of nodes")?;
        self.count("the minimum node tag")?;
        self.count("the maximum node tag")?;
        let mut read = 0usize;
        for _ in 0..blocks {
            let dim = self.int("the entity dimension (0 to 3)")?;
            if !(0..=3).contains(&dim) {
                return Err(self.syntax("the entity dimension (0 to 3)", &dim.to_string()));
            }
            self.int("the entity tag")?;
            let parametric = self.int("the parametric flag (0 or 1)")?;
            if parametric != 0 && parametric != 1 {
                return Err(self.syntax("the parametric flag (0 or 1)", &parametric.to_string()));
            }
            let n = self.count("the number of nodes in the block")?;
            let mut tags = Vec::new();
            for _ in 0..n {
                tags.push(self.node_tag("a node tag")?);
            }
            let extra = if parametric == 1 { dim as usize } else { 0 };
            for tag in tags {
                let x = self.real("a node x coordinate")?;
                let y = self.real("a node y coordinate")?;
                let z = self.real("a node z coordinate")?;
                for _ in 0..extra {
                    self.real("a parametric node coordinate")?;
                }
                self.add_node(tag, Vector3::new(x, y, z))?;
            }
            read = read.saturating_add(n);
        }
        if read != total {
            return Err(self.syntax(
                format!("{total} nodes in the blocks, as the $Nodes header says"),
                &read.to_string(),
            ));
        }
        self.expect_end("Nodes")
    }

    fn nodes_22(&mut self) -> Res<()> {
        let n = self.count("the number of nodes")?;
        for _ in 0..n {
            let tag = self.node_tag("a node tag")?;
            let x = self.real("a node x coordinate")?;
            let y = self.real("a node y coordinate")?;
            let z = self.real("a node z coordinate")?;
            self.add_node(tag, Vector3::new(x, y, z))?;
        }
        self.expect_end("Nodes")
    }

    /// Index into `groups` for a list of physical tags (sharing the empty list).
    fn group_of(&mut self, tags: Vec<i64>) -> usize {
        if let Some(&g) = self.group_index.get(&tags) {
            return g;
        }
        self.groups.push(tags.clone());
        self.group_index.insert(tags, self.groups.len() - 1);
        self.groups.len() - 1
    }

    /// Stores a triangle record `tag n1 n2 n3` (fields from `first_node`).
    fn triangle(&mut self, toks: &[&str], first_node: usize, group: usize) -> Res<()> {
        let tag: u64 = self.field(toks, 0, "an element tag", "a positive integer")?;
        if toks.len() != first_node + 3 {
            return Err(self.syntax(
                "a 3-node triangle record (exactly three node tags)",
                &toks.join(" "),
            ));
        }
        let mut nodes = [0u64; 3];
        for (k, n) in nodes.iter_mut().enumerate() {
            *n = self.field(toks, first_node + k, "a node tag", "a positive integer")?;
        }
        self.triangles.push(RawTriangle {
            line: self.line,
            tag,
            nodes,
            group,
        });
        Ok(())
    }

    /// Gmsh writes a 2.2 element once per physical group it belongs to (under a new tag):
    /// a triangle with the nodes of an earlier one is that triangle again, and only adds its
    /// physical tags to it.
    fn merge_repeated_triangle(&mut self) {
        let Some(last) = self.triangles.last() else {
            return;
        };
        let mut key = last.nodes;
        key.sort_unstable();
        let new = self.triangles.len() - 1;
        let first = *self.triangle_index.entry(key).or_insert(new);
        if first == new {
            return;
        }
        let group = last.group;
        self.triangles.pop();
        let mut tags = self.groups[self.triangles[first].group].clone();
        for &p in &self.groups[group] {
            if !tags.contains(&p) {
                tags.push(p);
            }
        }
        self.triangles[first].group = self.group_of(tags);
    }

    /// Stores a 2-node line record `tag n1 n2` (fields from `first_node`) of a physical group.
    fn line_element(&mut self, toks: &[&str], first_node: usize, group: usize) -> Res<()> {
        let tag: u64 = self.field(toks, 0, "an element tag", "a positive integer")?;
        if toks.len() != first_node + 2 {
            return Err(self.syntax(
                "a 2-node line record (exactly two node tags)",
                &toks.join(" "),
            ));
        }
        let mut nodes = [0u64; 2];
        for (k, n) in nodes.iter_mut().enumerate() {
            *n = self.field(toks, first_node + k, "a node tag", "a positive integer")?;
        }
        if nodes[0] == nodes[1] {
            return Err(self.syntax(
                "a 2-node line record with two different node tags",
                &toks.join(" "),
            ));
        }
        self.line_elements.push(RawLine {
            line: self.line,
            tag,
            nodes,
            group,
        });
        Ok(())
    }

    /// Stores a 1-node point record `tag node` (the node from `first_node`) of a physical
    /// group.
    fn point_element(&mut self, toks: &[&str], first_node: usize, group: usize) -> Res<()> {
        if toks.len() != first_node + 1 {
            return Err(self.syntax(
                "a 1-node point record (exactly one node tag)",
                &toks.join(" "),
            ));
        }
        let node = self.field(toks, first_node, "a node tag", "a positive integer")?;
        self.point_elements.push(RawPoint {
            line: self.line,
            node,
            group,
        });
        Ok(())
    }

    fn unsupported(&self, element_type: i64) -> MeshError {
        MeshError::GmshElementType {
            file: self.file.to_string(),
            line: self.line,
            element_type,
            name: element_name(element_type).1,
        }
    }

    fn elements_41(&mut self) -> Res<()> {
        let blocks = self.count("the number of element entity blocks")?;
        let total = self.count("the number of elements")?;
        self.count("the minimum element tag")?;
        self.count("the maximum element tag")?;
        let mut read = 0usize;
        for _ in 0..blocks {
            let dim = self.int("the entity dimension (0 to 3)")?;
            if !(0..=3).contains(&dim) {
                return Err(self.syntax("the entity dimension (0 to 3)", &dim.to_string()));
            }
            let entity = self.int("the entity tag")?;
            let ty = self.int("the element type")?;
            let n = self.count("the number of elements in the block")?;
            let surface = dim == 2;
            if surface && ty != 2 {
                return Err(self.unsupported(ty));
            }
            // only 2-node lines of physical curves and points of physical points are kept
            let kept_line = dim == 1 && ty == 1;
            let kept_point = dim == 0 && ty == 15;
            let group = match dim {
                2 => self.entity_group(entity, "surface")?,
                1 if kept_line => self.entity_group(entity, "curve")?,
                0 if kept_point => self.entity_group(entity, "point")?,
                _ => 0,
            };
            for _ in 0..n {
                let toks = self.record("an element record")?;
                if surface {
                    self.triangle(&toks, 1, group)?;
                } else if kept_line && group != 0 {
                    self.line_element(&toks, 1, group)?;
                } else if kept_point && group != 0 {
                    self.point_element(&toks, 1, group)?;
                }
            }
            read = read.saturating_add(n);
        }
        if read != total {
            return Err(self.syntax(
                format!("{total} elements in the blocks, as the $Elements header says"),
                &read.to_string(),
            ));
        }
        self.expect_end("Elements")
    }

    /// Index into `groups` of the physical tags of entity `tag` of dimension `kind`
    /// ("surface", "curve" or "point"), from `$Entities`; none when the file has no
    /// `$Entities`.
    fn entity_group(&mut self, tag: i64, kind: &'static str) -> Res<usize> {
        let map = match kind {
            "surface" => &self.surface_groups,
            "point" => &self.point_groups,
            _ => &self.curve_groups,
        };
        let tags = match map {
            None => Vec::new(),
            Some(map) => match map.get(&tag) {
                Some(t) => t.clone(),
                None => {
                    return Err(MeshError::GmshMissingEntity {
                        file: self.file.to_string(),
                        line: self.line,
                        kind,
                        tag,
                    })
                }
            },
        };
        Ok(self.group_of(tags))
    }

    fn elements_22(&mut self) -> Res<()> {
        let n = self.count("the number of elements")?;
        for _ in 0..n {
            let toks = self.record("an element record")?;
            let ty: i64 = self.field(&toks, 1, "an element type", "an integer")?;
            match (ty, element_name(ty).0) {
                (1 | 2 | 15, _) => {
                    let ntags: usize =
                        self.field(&toks, 2, "the number of tags", "a non-negative integer")?;
                    let physical: i64 = if ntags > 0 {
                        self.field(&toks, 3, "the physical tag", "an integer")?
                    } else {
                        0
                    };
                    let group = self.group_of(if physical != 0 {
                        vec![physical]
                    } else {
                        Vec::new()
                    });
                    let first = ntags.checked_add(3).ok_or_else(|| {
                        self.syntax("a sensible number of tags", &ntags.to_string())
                    })?;
                    if ty == 2 {
                        self.triangle(&toks, first, group)?;
                        self.merge_repeated_triangle();
                    } else if group != 0 && ty == 1 {
                        self.line_element(&toks, first, group)?;
                    } else if group != 0 {
                        self.point_element(&toks, first, group)?;
                    }
                }
                (_, Some(0 | 1 | 3)) => {}
                _ => return Err(self.unsupported(ty)),
            }
        }
        self.expect_end("Elements")
    }

    // ----- result -----

    fn build(self) -> Res<Mesh> {
        if self.triangles.is_empty() {
            return Err(MeshError::GmshNoTriangles {
                file: self.file.to_string(),
            });
        }
        for t in &self.triangles {
            if let Some(&node) = t.nodes.iter().find(|n| !self.nodes.contains_key(n)) {
                return Err(MeshError::GmshMissingNode {
                    file: self.file.to_string(),
                    line: t.line,
                    element: t.tag,
                    node,
                });
            }
        }
        let mut used: Vec<u64> = self.triangles.iter().flat_map(|t| t.nodes).collect();
        used.sort_unstable();
        used.dedup();
        let index: HashMap<u64, usize> = used.iter().enumerate().map(|(i, &t)| (t, i)).collect();
        let nodes = used.iter().map(|t| self.nodes[t]).collect();
        let triangles = self
            .triangles
            .iter()
            .map(|t| t.nodes.map(|n| index[&n]))
            .collect();
        let mut triangle_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
        for (e, t) in self.triangles.iter().enumerate() {
            for &p in &self.groups[t.group] {
                let set = triangle_sets.entry(self.group_name(2, p)).or_default();
                if set.last() != Some(&e) {
                    set.push(e);
                }
            }
        }
        let (edge_sets, mut node_sets) = self.line_sets(&index)?;
        self.add_point_sets(&index, &mut node_sets)?;
        Ok(Mesh {
            nodes,
            triangles,
            node_sets,
            edge_sets,
            triangle_sets,
        })
    }

    /// The name of physical group `tag` of dimension `dim`.
    fn group_name(&self, dim: i64, tag: i64) -> String {
        self.physical_names
            .get(&(dim, tag))
            .cloned()
            .unwrap_or_else(|| format!("physical-{tag}"))
    }

    /// Edge and node sets of the physical lines, in the compact numbering `index` of the
    /// triangles' nodes.
    fn line_sets(&self, index: &HashMap<u64, usize>) -> Res<(SetMap<[usize; 2]>, SetMap<usize>)> {
        let mut edges: SetMap<[usize; 2]> = BTreeMap::new();
        let mut nodes: SetMap<usize> = BTreeMap::new();
        for l in &self.line_elements {
            for &p in &self.groups[l.group] {
                let name = self.group_name(1, p);
                let pair = self.line_nodes(l, &name, index)?;
                let set = nodes.entry(name.clone()).or_default();
                for n in pair {
                    if !set.contains(&n) {
                        set.push(n);
                    }
                }
                edges.entry(name).or_default().push(pair);
            }
        }
        Ok((edges, nodes))
    }

    /// The physical points' nodes into `sets` (in the compact numbering `index`), each once.
    fn add_point_sets(&self, index: &HashMap<u64, usize>, sets: &mut SetMap<usize>) -> Res<()> {
        for p in &self.point_elements {
            for &tag in &self.groups[p.group] {
                let name = self.group_name(0, tag);
                let node = *index
                    .get(&p.node)
                    .ok_or_else(|| MeshError::GmshPointOffSurface {
                        file: self.file.to_string(),
                        line: p.line,
                        group: name.clone(),
                        node: p.node,
                    })?;
                let set = sets.entry(name).or_default();
                if !set.contains(&node) {
                    set.push(node);
                }
            }
        }
        Ok(())
    }

    /// The compact indices of a line's nodes, which must exist and lie on triangles.
    fn line_nodes(&self, l: &RawLine, group: &str, index: &HashMap<u64, usize>) -> Res<[usize; 2]> {
        let mut out = [0; 2];
        for (slot, &node) in out.iter_mut().zip(&l.nodes) {
            if !self.nodes.contains_key(&node) {
                return Err(MeshError::GmshMissingNode {
                    file: self.file.to_string(),
                    line: l.line,
                    element: l.tag,
                    node,
                });
            }
            *slot = *index
                .get(&node)
                .ok_or_else(|| MeshError::GmshLineOffSurface {
                    file: self.file.to_string(),
                    line: l.line,
                    group: group.to_string(),
                    node,
                })?;
        }
        Ok(out)
    }
}

type SetMap<T> = BTreeMap<String, Vec<T>>;

/// Dimension (when known) and description of a Gmsh element type.
fn element_name(ty: i64) -> (Option<u8>, &'static str) {
    match ty {
        15 => (Some(0), "1-node point"),
        1 => (Some(1), "2-node line"),
        8 => (Some(1), "3-node line"),
        26 => (Some(1), "4-node line"),
        27 => (Some(1), "5-node line"),
        28 => (Some(1), "6-node line"),
        2 => (Some(2), "3-node triangle"),
        3 => (Some(2), "4-node quadrangle"),
        9 => (Some(2), "6-node second-order triangle"),
        10 => (Some(2), "9-node second-order quadrangle"),
        16 => (Some(2), "8-node second-order quadrangle"),
        20 => (Some(2), "9-node third-order incomplete triangle"),
        21 => (Some(2), "10-node third-order triangle"),
        22 => (Some(2), "12-node fourth-order incomplete triangle"),
        23 => (Some(2), "15-node fourth-order triangle"),
        24 => (Some(2), "15-node fifth-order incomplete triangle"),
        25 => (Some(2), "21-node fifth-order triangle"),
        4 => (Some(3), "4-node tetrahedron"),
        5 => (Some(3), "8-node hexahedron"),
        6 => (Some(3), "6-node prism"),
        7 => (Some(3), "5-node pyramid"),
        11 => (Some(3), "10-node second-order tetrahedron"),
        12 => (Some(3), "27-node second-order hexahedron"),
        13 => (Some(3), "18-node second-order prism"),
        14 => (Some(3), "14-node second-order pyramid"),
        17 => (Some(3), "20-node second-order hexahedron"),
        18 => (Some(3), "15-node second-order prism"),
        19 => (Some(3), "13-node second-order pyramid"),
        29 => (Some(3), "20-node third-order tetrahedron"),
        30 => (Some(3), "35-node fourth-order tetrahedron"),
        31 => (Some(3), "56-node fifth-order tetrahedron"),
        92 => (Some(3), "64-node third-order hexahedron"),
        93 => (Some(3), "125-node fourth-order hexahedron"),
        _ => (None, "unknown element type"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    macro_rules! fixture {
        ($name:literal) => {
            concat!(env!("CARGO_MANIFEST_DIR"), "/tests/meshes/", $name)
        };
    }

    fn read(path: &str) -> Result<Mesh, MeshError> {
        Mesh::read_gmsh(Path::new(path))
    }

    #[test]
    fn square_41_with_named_surface() {
        let m = read(fixture!("square_v41.msh")).unwrap();
        m.check().unwrap();
        // node tags 10..40 plus a point-entity node never used by a triangle
        assert_eq!(m.nodes.len(), 4);
        assert_eq!(m.triangles.len(), 2);
        assert_eq!(m.triangle_set("plate").unwrap(), &[0, 1]);
        assert_eq!(m.triangle_sets.len(), 1);
        assert!((m.total_area() - 2.0 * 2.0).abs() < 1e-12);
        for e in 0..2 {
            assert!(m.triangle_normal(e).z > 0.999);
        }
        // renumbered by increasing tag: tag 10 at (−1, −1), tag 40 at (−1, 1)
        assert_eq!(m.nodes[0], Vector3::new(-1.0, -1.0, 0.0));
        assert_eq!(m.nodes[3], Vector3::new(-1.0, 1.0, 0.0));
        assert_eq!(m.boundary_edges().len(), 4);
        assert!(m.region("plate").unwrap().triangles.len() == 2);
        // the physical curve "edge" holds the line element from tag 10 to tag 20
        assert_eq!(m.edge_set("edge").unwrap(), &[[0, 1]]);
        assert_eq!(m.node_set("edge").unwrap(), &[0, 1]);
    }

    #[test]
    fn physical_lines_41_become_edge_and_node_sets() {
        let m = read(fixture!("square_lines_v41.msh")).unwrap();
        m.check().unwrap();
        assert_eq!(m.nodes.len(), 9);
        assert_eq!(
            m.triangle_set("plate").unwrap(),
            &(0..8).collect::<Vec<_>>()[..]
        );
        // file orientation kept (clamp runs from the top down), nodes by first appearance
        assert_eq!(m.edge_set("clamp").unwrap(), &[[6, 3], [3, 0]]);
        assert_eq!(m.node_set("clamp").unwrap(), &[6, 3, 0]);
        // one curve entity in two physical groups, one of them unnamed
        for name in ["hinge", "physical-3"] {
            assert_eq!(m.edge_set(name).unwrap(), &[[1, 4], [4, 7]]);
            assert_eq!(m.node_set(name).unwrap(), &[1, 4, 7]);
        }
        // the bottom curve has no physical group; the physical point is a node set, no edges
        assert_eq!(m.edge_sets.len(), 3);
        assert_eq!(m.node_sets.len(), 4);
        assert_eq!(m.node_set("corner").unwrap(), &[0]);
        assert_eq!(m.nodes[0], Vector3::new(0.0, 0.0, 0.0));
        for [a, b] in m.edge_set("hinge").unwrap() {
            assert!((m.nodes[*a].x - 1.0).abs() < 1e-15 && (m.nodes[*b].x - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn tetrahedron_41_with_two_groups() {
        let mut m = read(fixture!("tetra_v41.msh")).unwrap();
        m.check().unwrap();
        assert_eq!(m.nodes.len(), 4);
        assert_eq!(m.triangles.len(), 4);
        assert!(m.is_closed());
        assert_eq!(m.euler_characteristic(), 2);
        // the file lists the faces inward; orient_outward repairs that
        assert!(m.signed_volume() < 0.0);
        assert!(m.orient_outward());
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-14);
        assert_eq!(m.triangle_set("base").unwrap().len(), 1);
        assert_eq!(m.triangle_set("sides").unwrap().len(), 3);
        let sides = m.region("sides").unwrap();
        assert_eq!(sides.triangles.len(), 3);
        assert_eq!(sides.nodes.len(), 4);
        assert_eq!(sides.boundary_edges().len(), 3);
        let base = m.region("base").unwrap();
        assert_eq!(base.nodes.len(), 3);
        assert!((base.total_area() - 0.5).abs() < 1e-14);
        assert!(matches!(
            m.region("lid"),
            Err(MeshError::NoSuchRegion { .. })
        ));
    }

    #[test]
    fn legacy_22_file() {
        let m = read(fixture!("square_v22.msh")).unwrap();
        m.check().unwrap();
        assert_eq!(m.nodes.len(), 5);
        assert_eq!(m.triangles.len(), 4);
        assert_eq!(m.triangle_set("left").unwrap(), &[0, 3]);
        assert_eq!(m.triangle_set("physical-7").unwrap(), &[1, 2]);
        assert!((m.total_area() - 1.0).abs() < 1e-14);
        assert_eq!(m.euler_characteristic(), 1);
        // lines of physical 7 (named for dimension 1): tags 1→2 and 2→3
        assert_eq!(m.edge_set("curve-seven").unwrap(), &[[0, 1], [1, 2]]);
        assert_eq!(m.node_set("curve-seven").unwrap(), &[0, 1, 2]);
        assert_eq!(m.edge_sets.len(), 1);
    }

    /// Physical points in a 2.2 file (element type 15, its physical tag first) become node
    /// sets, a named and an unnamed one; a point on a node no triangle uses is refused with
    /// its group's name, in both versions.
    #[test]
    fn physical_points_become_node_sets_and_must_lie_on_the_surface() {
        let head = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n0 4 \"load\"\n$EndPhysicalNames\n\
                    $Nodes\n5\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n5 9 9 9\n$EndNodes\n";
        let text = format!(
            "{head}$Elements\n4\n1 2 2 1 1 1 2 3\n2 2 2 1 1 1 3 4\n3 15 2 4 1 3\n4 15 2 8 2 1\n$EndElements\n"
        );
        let m = Mesh::from_gmsh_str(&text, "points.msh").unwrap();
        assert_eq!(m.node_set("load").unwrap(), &[2]);
        assert_eq!(m.node_set("physical-8").unwrap(), &[0]);
        assert_eq!(m.node_sets.len(), 2);
        let off = format!(
            "{head}$Elements\n3\n1 2 2 1 1 1 2 3\n2 2 2 1 1 1 3 4\n3 15 2 4 1 5\n$EndElements\n"
        );
        let err = Mesh::from_gmsh_str(&off, "points.msh")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("physical point 'load' is node tag 5, which no triangle uses"),
            "{err}"
        );
        // 4.1: the point entity's physical tag from $Entities
        let v41 = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n0 4 \"tip\"\n$EndPhysicalNames\n\
                   $Entities\n1 0 1 0\n1 1 1 0 1 4\n1 0 0 0 1 1 0 0 0\n$EndEntities\n\
                   $Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n1 1 0\n$EndNodes\n\
                   $Elements\n2 2 1 2\n2 1 2 1\n1 1 2 3\n0 1 15 1\n2 3\n$EndElements\n";
        let m = Mesh::from_gmsh_str(v41, "tip.msh").unwrap();
        assert_eq!(m.node_set("tip").unwrap(), &[2]);
    }

    /// Gmsh's 2.2 export writes an element once per physical group (regression: the second
    /// copy became a second, coincident triangle).
    #[test]
    fn legacy_22_repeated_triangle_is_one_triangle_in_both_groups() {
        let text = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n2 1 \"arm\"\n2 2 \"tip\"\n$EndPhysicalNames\n\
                    $Nodes\n4\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n$EndNodes\n\
                    $Elements\n3\n1 2 2 1 1 1 2 3\n2 2 2 1 1 1 3 4\n3 2 2 2 1 1 3 4\n$EndElements\n";
        let m = Mesh::from_gmsh_str(text, "repeat.msh").unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.triangle_set("arm").unwrap(), &[0, 1]);
        assert_eq!(m.triangle_set("tip").unwrap(), &[1]);
    }

    fn err(name: &str) -> (MeshError, String) {
        let path = format!("{}/tests/meshes/{name}", env!("CARGO_MANIFEST_DIR"));
        let e = read(&path).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(name), "message names the file: {msg}");
        (e, msg)
    }

    #[test]
    fn bad_files_fail_with_the_right_error() {
        let (e, msg) = err("bad_binary.msh");
        assert!(matches!(e, MeshError::GmshBinary { line: 2, .. }), "{msg}");
        assert!(msg.contains("ASCII"));
        let (e, msg) = err("bad_version.msh");
        assert!(matches!(e, MeshError::GmshVersion { line: 2, .. }), "{msg}");
        assert!(msg.contains("3.0") && msg.contains("4.1") && msg.contains("2.2"));
        let (e, msg) = err("bad_truncated_nodes.msh");
        match &e {
            MeshError::GmshTruncated { section, line, .. } => {
                assert_eq!(section, "$Nodes");
                assert_eq!(*line, 14);
            }
            _ => panic!("{msg}"),
        }
        let (e, msg) = err("bad_quads.msh");
        assert!(
            matches!(
                e,
                MeshError::GmshElementType {
                    element_type: 3,
                    line: 22,
                    ..
                }
            ),
            "{msg}"
        );
        assert!(msg.contains("3-node triangles"));
        let (e, msg) = err("bad_missing_node.msh");
        assert!(
            matches!(
                e,
                MeshError::GmshMissingNode {
                    node: 7,
                    element: 2,
                    line: 24,
                    ..
                }
            ),
            "{msg}"
        );
        let (e, msg) = err("bad_line_off_surface.msh");
        assert!(
            matches!(
                &e,
                MeshError::GmshLineOffSurface { node: 9, line: 20, group, .. } if group == "clamp"
            ),
            "{msg}"
        );
        assert!(msg.contains("'clamp'"), "{msg}");
        let missing = Mesh::read_gmsh(Path::new("/nonexistent/x.msh")).unwrap_err();
        assert!(matches!(missing, MeshError::Io { .. }));
        assert!(missing.to_string().contains("/nonexistent/x.msh"));
    }

    #[test]
    fn malformed_text_gives_errors_with_line_numbers() {
        let cases: &[(&str, usize, &str)] = &[
            ("", 1, "$MeshFormat"),
            ("hello\n", 1, "$MeshFormat"),
            ("$MeshFormat\n4.1 0 8\n", 2, "$EndMeshFormat"),
            ("$MeshFormat\nfour 0 8\n$EndMeshFormat\n", 2, "version"),
            ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 0 x\n$EndNodes\n", 6, "z"),
            ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 0 nan\n$EndNodes\n", 6, "finite"),
            ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Comments\nno end\n", 5, "$EndComments"),
            ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n0\n$EndNodes\n", 0, "no 3-node"),
            ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Elements\n1\n1 9 2 0 1 1 2 3 4 5 6\n$EndElements\n", 6, "6-node"),
            ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Elements\n1\n1 2 0 1 2\n$EndElements\n", 6, "three node tags"),
            ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 0 0\n2 0 0 0\n$EndNodes\n", 7, "$EndNodes"),
            ("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n2 1 plate\n$EndPhysicalNames\n", 6, "quoted"),
            ("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$EndNodes\n", 4, "no section is open"),
            ("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 0 0\n$EndEntities\n$Elements\n1 1 1 1\n2 5 2 1\n1 1 2 3\n$EndElements\n", 9, "surface entity 5"),
            ("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 0 0\n$EndEntities\n$Elements\n1 1 1 1\n1 4 1 1\n1 1 2\n$EndElements\n", 9, "curve entity 4"),
            ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Elements\n1\n1 1 2 3 1 1 2 3\n$EndElements\n", 6, "2-node line"),
            ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Elements\n1\n1 1 2 3 1 4 4\n$EndElements\n", 6, "two different node tags"),
            ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n$Elements\n2\n1 2 0 1 2 3\n2 1 2 3 1 1 8\n$EndElements\n", 13, "node tag 8"),
        ];
        for (text, line, needle) in cases {
            let e = Mesh::from_gmsh_str(text, "case.msh").unwrap_err();
            let msg = e.to_string();
            assert!(msg.contains(needle), "{text:?}: {msg}");
            assert!(msg.starts_with("case.msh"), "{msg}");
            if *line > 0 {
                assert!(
                    msg.starts_with(&format!("case.msh:{line}:")),
                    "{text:?}: {msg}"
                );
            }
        }
    }

    #[test]
    fn never_panics_on_damaged_input() {
        for name in [
            "square_v41.msh",
            "tetra_v41.msh",
            "square_v22.msh",
            "square_lines_v41.msh",
        ] {
            let path = format!("{}/tests/meshes/{name}", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(path).unwrap();
            // every prefix
            for cut in 0..text.len() {
                let _ = Mesh::from_gmsh_str(&text[..cut], name);
            }
            // every token replaced by junk, a huge number, a negative and a '$' marker
            let tokens: Vec<(usize, usize)> = text
                .match_indices(|c: char| !c.is_whitespace())
                .map(|(i, _)| i)
                .filter(|&i| i == 0 || text.as_bytes()[i - 1].is_ascii_whitespace())
                .map(|i| {
                    let len = text[i..]
                        .find(char::is_whitespace)
                        .unwrap_or(text.len() - i);
                    (i, len)
                })
                .collect();
            for &(i, len) in &tokens {
                for junk in ["x", "18446744073709551615", "-3", "$End", "1e999", "0", "7"] {
                    let damaged = format!("{}{}{}", &text[..i], junk, &text[i + len..]);
                    if let Ok(m) = Mesh::from_gmsh_str(&damaged, name) {
                        // whatever parses is at least index-consistent
                        assert!(m.triangles.iter().flatten().all(|&n| n < m.nodes.len()));
                    }
                }
            }
        }
    }
}
