//! Writing a highlight line model for other tools: JSON (the `sheen lines` contract), OBJ polylines and SVG.

use std::fmt::Write as _;

use serde::Serialize;

use super::{HighlightModel, NodeSite};
use crate::core::light::LightArray;
use crate::core::mesh::Topology;

#[derive(Serialize)]
struct NodeJson {
    position: [f64; 3],
    m: i64,
    edge: [u32; 2],
}

#[derive(Serialize)]
struct PolylineJson<'a> {
    m: i64,
    closed: bool,
    nodes: &'a [u32],
}

/// The nodes, serialized one by one as they are read (a list of them first would be another 40 bytes per
/// node at the moment a large export peaks).
struct NodesJson<'a> {
    model: &'a HighlightModel,
    topology: &'a Topology,
    source_of_vertex: &'a [u32],
}

impl Serialize for NodesJson<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.model.nodes.iter().map(|n| NodeJson {
            position: n.position.to_array(),
            m: n.m,
            edge: node_source_edge(n.site, self.topology, self.source_of_vertex),
        }))
    }
}

#[derive(Serialize)]
struct ModelJson<'a> {
    nodes: NodesJson<'a>,
    polylines: Vec<PolylineJson<'a>>,
}

/// The file vertices `[a, b]` a node lies between (`a == b` for a node at a vertex), mapped through
/// `source_of_vertex` so they are indices of the input file.
pub fn node_source_edge(site: NodeSite, topology: &Topology, source_of_vertex: &[u32]) -> [u32; 2] {
    match site {
        NodeSite::Vertex(v) => {
            let s = source_of_vertex[v as usize];
            [s, s]
        }
        NodeSite::Edge(e) => {
            let [a, b] = topology.edges()[e as usize];
            [source_of_vertex[a as usize], source_of_vertex[b as usize]]
        }
    }
}

/// The JSON form: `{"nodes":[{"position","m","edge"}], "polylines":[{"m","closed","nodes"}]}`, positions in
/// full f64 precision (shortest round-trip), `edge` in file vertex indices.
pub fn model_to_json(model: &HighlightModel, topology: &Topology, source_of_vertex: &[u32]) -> Vec<u8> {
    let doc = ModelJson {
        nodes: NodesJson { model, topology, source_of_vertex },
        polylines: model.polylines.iter().map(|p| PolylineJson { m: p.m, closed: p.closed, nodes: &p.nodes }).collect(),
    };
    // Serializing plain numbers and arrays cannot fail.
    serde_json::to_vec(&doc).unwrap_or_default()
}

/// OBJ with one `v` per node (in node order) and one `l` element per polyline (closed ones repeat their
/// first vertex), grouped per source as `o m<index>`.
pub fn model_to_obj(model: &HighlightModel) -> Vec<u8> {
    let mut out = String::with_capacity(model.nodes.len() * 64 + model.segments.len() * 12);
    out.push_str("# highlight lines written by Sheen\n");
    for n in &model.nodes {
        let _ = writeln!(out, "v {:?} {:?} {:?}", n.position.x, n.position.y, n.position.z);
    }
    let mut current_m = None;
    for p in &model.polylines {
        if current_m != Some(p.m) {
            let _ = writeln!(out, "o m{}", p.m);
            current_m = Some(p.m);
        }
        out.push('l');
        for &k in &p.nodes {
            let _ = write!(out, " {}", k + 1);
        }
        if p.closed {
            if let Some(&k) = p.nodes.first() {
                let _ = write!(out, " {}", k + 1);
            }
        }
        out.push('\n');
    }
    out.into_bytes()
}

/// SVG of the polylines in the light plane's coordinates: x along the sources (H), y across them, each
/// point being the node projected onto the plane. One `<polyline>`/`<polygon>` per line, with its `m`.
pub fn model_to_svg(model: &HighlightModel, light: &LightArray) -> Vec<u8> {
    let coords: Vec<(f64, f64)> = model.nodes.iter().map(|n| light.plane_coordinates(n.position)).collect();
    let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for &(x, y) in &coords {
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        (x0, y0, x1, y1) = (0.0, 0.0, 1.0, 1.0);
    }
    let size = (x1 - x0).max(y1 - y0).max(f64::MIN_POSITIVE);
    let margin = size * 0.02;
    let stroke = size * 0.002;
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="{} {} {} {}" width="1024" height="{}">"#,
        x0 - margin,
        -(y1 + margin),
        (x1 - x0) + 2.0 * margin,
        (y1 - y0) + 2.0 * margin,
        (1024.0 * ((y1 - y0) + 2.0 * margin) / ((x1 - x0) + 2.0 * margin)).round().clamp(1.0, 16384.0)
    );
    let _ = writeln!(out, r#"<g fill="none" stroke="black" stroke-width="{stroke}" stroke-linejoin="round">"#);
    for p in &model.polylines {
        let tag = if p.closed { "polygon" } else { "polyline" };
        let _ = write!(out, r#"<{tag} data-m="{}" points=""#, p.m);
        for (i, &k) in p.nodes.iter().enumerate() {
            let (x, y) = coords[k as usize];
            // SVG's y grows downwards; flip so the picture reads like the plane seen from its front.
            let _ = write!(out, "{}{},{}", if i == 0 { "" } else { " " }, x, -y);
        }
        out.push_str("\"/>\n");
    }
    out.push_str("</g>\n</svg>\n");
    out.into_bytes()
}
