//! Saving glTF / GLB byte for byte but for the moved positions, their normals, bounds and buffers.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;

use base64::Engine as _;
use glam::{DMat3, DMat4, DVec3};

use super::uri::percent_encode;
use super::*;
use crate::core::io::json_span::{self, Edit, Step};
use crate::core::io::{OutputFile, SaveContext};

/// Writes the file back with the new positions (and normals) of `ctx`, keeping every other byte; see the
/// module documentation. Returns the main file at `out` and any rewritten external buffers next to it.
pub(crate) fn write(backing: &GltfBacking, ctx: &SaveContext, out: &Path) -> Result<Vec<OutputFile>, String> {
    let n = backing.vertex_count;
    if ctx.positions.len() != n || ctx.moved.len() != n || ctx.normals.len() != n || ctx.normal_changed.len() != n {
        return Err(format!(
            "internal error: the save has data for {} vertices, the file has {n}",
            ctx.positions.len()
        ));
    }
    let mut buffers: Vec<Vec<u8>> = backing.buffers.iter().map(|b| b.bytes.clone()).collect();

    // Positions: the first instance in which a vertex moved decides the value of its accessor element.
    let mut written: HashMap<usize, Vec<bool>> = HashMap::new();
    let mut touched = BTreeSet::new();
    for inst in &backing.instances {
        let range = inst.first..inst.first + inst.count;
        if !ctx.moved[range.clone()].iter().any(|&m| m) {
            continue;
        }
        let layout = writable(backing, inst.position, "POSITION", inst)?;
        let inverse = inverse_of(inst)?;
        let done = written.entry(inst.position).or_insert_with(|| vec![false; layout.count]);
        for (j, i) in range.enumerate() {
            if !ctx.moved[i] || done[j] {
                continue;
            }
            done[j] = true;
            let local = inverse.transform_point3(ctx.positions[i]);
            let v = to_f32(local).ok_or_else(|| {
                format!("vertex {i} moved to {local} in the space of its node, beyond the range of f32")
            })?;
            put_vec3(&mut buffers, layout, j, v)?;
        }
        touched.insert(inst.position);
    }

    // Normals of the vertices whose mesh normal changed, likewise first instance first.
    let mut written_normals: HashMap<usize, Vec<bool>> = HashMap::new();
    for inst in &backing.instances {
        let Some(accessor) = inst.normal else { continue };
        let range = inst.first..inst.first + inst.count;
        if !range.clone().any(|i| ctx.normal_changed[i] && ctx.normals[i] != DVec3::ZERO) {
            continue;
        }
        let layout = writable(backing, accessor, "NORMAL", inst)?;
        let done = written_normals.entry(accessor).or_insert_with(|| vec![false; layout.count]);
        for (j, i) in range.enumerate() {
            if !ctx.normal_changed[i] || done[j] {
                continue;
            }
            let Some(local) = local_normal(inst.world, ctx.normals[i]) else { continue };
            done[j] = true;
            put_vec3(&mut buffers, layout, j, local)?;
        }
    }

    // New bounds of the written POSITION accessors, edited in the JSON text only where they changed.
    let mut edits = Vec::new();
    for &accessor in &touched {
        let Some(layout) = backing.accessors.get(&accessor) else { continue };
        let (min, max) = bounds(&buffers, layout)?;
        for (key, new, old) in [("min", min, layout.min), ("max", max, layout.max)] {
            if old == Some(new) {
                continue;
            }
            let path = [Step::Key("accessors"), Step::Index(accessor), Step::Key(key)];
            if let Some(range) = json_span::find(&backing.json, &path)? {
                let original = &backing.json[range.clone()];
                let separator = if original.windows(2).any(|w| w == b", ") { ", " } else { "," };
                edits.push(Edit { range, text: json_span::f32_array_text(&new, separator).into_bytes() });
            }
        }
    }

    // Buffers whose bytes changed.
    let changed: Vec<usize> = (0..buffers.len()).filter(|&k| buffers[k] != backing.buffers[k].bytes).collect();
    let external_changed: Vec<usize> = changed
        .iter()
        .copied()
        .filter(|&k| matches!(backing.buffers[k].source, BufferSource::External { .. }))
        .collect();
    let dir = out.parent().unwrap_or_else(|| Path::new(""));
    let stem = out.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "buffer".into());
    let replacing_input = crate::core::io::same_file(&backing.source_path, out);
    let mut files = Vec::new();
    for &k in &changed {
        let uri = match &backing.buffers[k].source {
            BufferSource::Bin | BufferSource::Unloaded { .. } => continue,
            BufferSource::DataUri { prefix } => {
                format!("{prefix}{}", base64::engine::general_purpose::STANDARD.encode(&buffers[k]))
            }
            BufferSource::External { .. } => {
                let name = if external_changed.len() == 1 { format!("{stem}.bin") } else { format!("{stem}_{k}.bin") };
                let path = dir.join(&name);
                check_bin_target(backing, &path, k, replacing_input)?;
                files.push(OutputFile { path, bytes: std::mem::take(&mut buffers[k]) });
                percent_encode(&name)
            }
        };
        let path = [Step::Key("buffers"), Step::Index(k), Step::Key("uri")];
        let range = json_span::find(&backing.json, &path)?
            .ok_or_else(|| format!("internal error: the uri of buffer {k} is not in the JSON text"))?;
        edits.push(Edit { range, text: json_span::string_literal(&uri).into_bytes() });
    }

    let json = if edits.is_empty() { None } else { Some(json_span::apply(&backing.json, &edits)?) };
    let main = match &backing.container {
        Container::Json => json.unwrap_or_else(|| backing.json.clone()),
        Container::Glb { chunks } => assemble_glb(backing, chunks, json, &buffers)?,
    };
    files.insert(0, OutputFile { path: out.to_path_buf(), bytes: main });
    Ok(files)
}

/// The layout of `accessor` when Sheen can write into it in place (FLOAT VEC3, not sparse, in a buffer view).
pub(super) fn writable<'b>(
    backing: &'b GltfBacking,
    accessor: usize,
    semantic: &str,
    inst: &Instance,
) -> Result<&'b AccessorLayout, String> {
    let layout =
        backing.accessors.get(&accessor).ok_or_else(|| format!("internal error: no layout for accessor {accessor}"))?;
    let why = if !layout.float_vec3 {
        Some("it is not FLOAT VEC3")
    } else if layout.sparse || layout.buffer.is_none() {
        Some("it is sparse")
    } else {
        None
    };
    match why {
        Some(why) => Err(format!(
            "cannot save into {semantic} accessor {accessor} of mesh {} primitive {}: {why}",
            inst.mesh, inst.primitive
        )),
        None => Ok(layout),
    }
}

/// The world-to-local transform of an instance, when its world matrix can be inverted.
pub(super) fn inverse_of(inst: &Instance) -> Result<DMat4, String> {
    let det = inst.world.determinant();
    let inverse = inst.world.inverse();
    if det == 0.0 || !det.is_finite() || !inverse.is_finite() {
        let placed = inst.node.map_or_else(|| "the root".to_string(), |n| format!("node {n}"));
        return Err(format!(
            "cannot save moved vertices of mesh {}: the transform of {placed} cannot be inverted",
            inst.mesh
        ));
    }
    Ok(inverse)
}

/// The local-space f32 unit normal stored for world normal `n` under `world`, or `None` when it is undefined.
///
/// World normals of a transformed surface are `M⁻ᵀ n` (M the linear part), so the local normal is `Mᵀ n`,
/// normalized. The mesh computes normals from the world triangles, whose winding a mirroring transform
/// (negative determinant) reverses, so for those the sign is flipped back.
pub(super) fn local_normal(world: DMat4, n: DVec3) -> Option<[f32; 3]> {
    if n == DVec3::ZERO || !n.is_finite() {
        return None;
    }
    let linear = DMat3::from_mat4(world);
    let sign = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
    let local = (linear.transpose() * n * sign).try_normalize()?;
    to_f32(local)
}

/// `v` as f32, or `None` when a coordinate is outside the f32 range.
pub(super) fn to_f32(v: DVec3) -> Option<[f32; 3]> {
    let f = v.to_array().map(|c| c as f32);
    f.iter().all(|c| c.is_finite()).then_some(f)
}

/// The bytes of element `j` of a FLOAT VEC3 accessor, mutably.
pub(super) fn element_mut<'a>(
    buffers: &'a mut [Vec<u8>],
    layout: &AccessorLayout,
    j: usize,
) -> Result<&'a mut [u8], String> {
    let at = j.checked_mul(layout.stride).and_then(|o| o.checked_add(layout.start));
    layout
        .buffer
        .zip(at)
        .and_then(|(b, at)| buffers.get_mut(b)?.get_mut(at..at.checked_add(VEC3_SIZE)?))
        .ok_or_else(|| format!("internal error: element {j} of an accessor lies outside its buffer"))
}

/// Writes `v` as little-endian f32 into element `j` of a FLOAT VEC3 accessor.
pub(super) fn put_vec3(buffers: &mut [Vec<u8>], layout: &AccessorLayout, j: usize, v: [f32; 3]) -> Result<(), String> {
    let slot = element_mut(buffers, layout, j)?;
    for (dst, c) in slot.chunks_exact_mut(4).zip(v) {
        dst.copy_from_slice(&c.to_le_bytes());
    }
    Ok(())
}

/// Component-wise minimum and maximum over all elements of a FLOAT VEC3 accessor, as now in `buffers`.
pub(super) fn bounds(buffers: &[Vec<u8>], layout: &AccessorLayout) -> Result<([f32; 3], [f32; 3]), String> {
    let mut min = [f32::INFINITY; 3];
    let mut max = [f32::NEG_INFINITY; 3];
    let buffer = layout.buffer.and_then(|b| buffers.get(b)).ok_or("internal error: accessor without a buffer")?;
    for j in 0..layout.count {
        let at = layout.start + j * layout.stride;
        let bytes = buffer.get(at..at + VEC3_SIZE).ok_or("internal error: accessor element outside its buffer")?;
        for (k, c) in bytes.chunks_exact(4).enumerate() {
            let v = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
            min[k] = min[k].min(v);
            max[k] = max[k].max(v);
        }
    }
    Ok((min, max))
}

/// Refuses to write a rewritten buffer over a file the output still references or over an input buffer
/// (unless the whole input is being replaced, which the caller allowed explicitly).
pub(super) fn check_bin_target(
    backing: &GltfBacking,
    target: &Path,
    buffer: usize,
    replacing_input: bool,
) -> Result<(), String> {
    let dir = target.parent().unwrap_or_else(|| Path::new(""));
    for (k, b) in backing.buffers.iter().enumerate() {
        let (path, relative) = match &b.source {
            BufferSource::External { path, relative } => (Some(path), relative),
            BufferSource::Unloaded { relative: Some(relative) } => (None, relative),
            _ => continue,
        };
        if k == buffer {
            if !replacing_input && path.is_some_and(|p| crate::core::io::same_file(p, target)) {
                return Err(format!(
                    "saving would overwrite {}, a buffer file of the input (choose another output name)",
                    target.display()
                ));
            }
            continue;
        }
        let kept = dir.join(relative);
        if crate::core::io::same_file(&kept, target)
            || (!replacing_input && path.is_some_and(|p| crate::core::io::same_file(p, target)))
        {
            return Err(format!(
                "saving would overwrite {}, a buffer file the model uses (choose another output name)",
                target.display()
            ));
        }
    }
    Ok(())
}

/// A GLB with the same chunks in the same order: the JSON chunk (edited and re-padded with spaces if `json`
/// is given, else verbatim), the BIN chunk from `buffers`, and other chunks verbatim.
pub(super) fn assemble_glb(
    backing: &GltfBacking,
    chunks: &[Chunk],
    json: Option<Vec<u8>>,
    buffers: &[Vec<u8>],
) -> Result<Vec<u8>, String> {
    let json = json.map(|mut j| {
        while let Some(b' ' | 0) = j.last() {
            j.pop();
        }
        while !j.len().is_multiple_of(4) {
            j.push(b' ');
        }
        j
    });
    let mut parts: Vec<([u8; 4], &[u8])> = Vec::with_capacity(chunks.len());
    for chunk in chunks {
        let data: &[u8] = match &chunk.data {
            ChunkData::Json => json.as_deref().unwrap_or(&backing.json),
            ChunkData::Bin(b) => {
                buffers.get(*b).map(Vec::as_slice).ok_or("internal error: BIN chunk buffer missing")?
            }
            ChunkData::Raw(d) => d,
        };
        parts.push((chunk.kind, data));
    }
    let total = GLB_HEADER + parts.iter().map(|(_, d)| CHUNK_HEADER + d.len()).sum::<usize>();
    let total32 = u32::try_from(total).map_err(|_| format!("the GLB would be {total} bytes, more than 4 GiB"))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    for (kind, data) in parts {
        // Each chunk is shorter than the whole, which fits in u32.
        out.extend_from_slice(&(data.len() as u32).to_le_bytes());
        out.extend_from_slice(&kind);
        out.extend_from_slice(data);
    }
    Ok(out)
}
