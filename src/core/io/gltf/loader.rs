//! The loader's walk over the placed primitives: each instance's positions, taken to world space, and
//! its triangles, with the file-vertex bookkeeping a byte-preserving save needs.

use crate::core::io::FormatError;
use std::collections::HashMap;

use glam::{DMat4, DVec3};
use gltf::mesh::Mode;

use super::load::*;
use super::*;

/// Accumulates the file vertices and triangles of the loaded primitives.
pub(super) struct Loader<'b> {
    /// The document's buffers.
    pub(super) buffers: &'b [BufferData],
    /// File vertex positions so far (world space).
    pub(super) positions: Vec<DVec3>,
    /// Triangles so far (file vertex indices).
    pub(super) triangles: Vec<[u32; 3]>,
    /// Layouts of the POSITION and NORMAL accessors met.
    pub(super) accessors: HashMap<usize, AccessorLayout>,
    /// Primitive instances so far.
    pub(super) instances: Vec<Instance>,
    /// Number of point and line primitives skipped.
    pub(super) skipped_modes: usize,
    /// Number of trailing indices that did not make a whole triangle.
    pub(super) leftover_indices: usize,
    /// Number of primitives whose NORMAL attribute cannot be updated.
    pub(super) unwritable_normals: usize,
}

impl Loader<'_> {
    /// Loads every triangle primitive of `mesh` placed by `node` with `world`.
    pub(super) fn load_mesh(
        &mut self,
        node: Option<usize>,
        world: DMat4,
        mesh: &gltf::Mesh<'_>,
    ) -> Result<(), FormatError> {
        for primitive in mesh.primitives() {
            self.load_primitive(node, world, mesh.index(), &primitive)?;
        }
        Ok(())
    }

    /// Loads one primitive instance (or skips it, when it is not made of triangles).
    fn load_primitive(
        &mut self,
        node: Option<usize>,
        world: DMat4,
        mesh: usize,
        primitive: &gltf::Primitive<'_>,
    ) -> Result<(), FormatError> {
        let name = format!("mesh {mesh} primitive {}", primitive.index());
        let mode = primitive.mode();
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            self.skipped_modes += 1;
            return Ok(());
        }
        let accessor = primitive
            .get(&gltf::Semantic::Positions)
            .ok_or_else(|| FormatError::Malformed(format!("{name} has no POSITION attribute")))?;
        if accessor.data_type() != gltf::accessor::DataType::F32
            || accessor.dimensions() != gltf::accessor::Dimensions::Vec3
        {
            return Err(FormatError::Unsupported(format!(
                "{name}: POSITION accessor {} is not FLOAT VEC3 (quantized positions are not supported)",
                accessor.index()
            )));
        }
        let layout = check_accessor(&accessor, self.buffers)?;
        let count = layout.count;
        let first = self.positions.len();
        if first.saturating_add(count) > u32::MAX as usize {
            return Err(FormatError::TooLarge("more vertices than Sheen's 32-bit indices can address".into()));
        }
        let buffers = self.buffers;
        let get = |b: gltf::Buffer<'_>| buffers.get(b.index()).map(|d| d.bytes.as_slice());
        let reader = primitive.reader(get);
        let local: Vec<[f32; 3]> = guarded(|| reader.read_positions().map(|it| it.collect())).ok_or_else(|| {
            FormatError::Malformed(format!("{name}: cannot read POSITION accessor {}", accessor.index()))
        })?;
        if local.len() != count {
            return Err(FormatError::Malformed(format!(
                "{name}: POSITION accessor {} yields {} of its {count} elements",
                accessor.index(),
                local.len()
            )));
        }
        let indices: Vec<u32> = match primitive.indices() {
            Some(ia) => {
                if ia.dimensions() != gltf::accessor::Dimensions::Scalar
                    || !matches!(
                        ia.data_type(),
                        gltf::accessor::DataType::U8 | gltf::accessor::DataType::U16 | gltf::accessor::DataType::U32
                    )
                {
                    return Err(FormatError::Malformed(format!(
                        "{name}: index accessor {} is not unsigned integer SCALAR",
                        ia.index()
                    )));
                }
                let il = check_accessor(&ia, self.buffers)?;
                let v: Vec<u32> =
                    guarded(|| reader.read_indices().map(|it| it.into_u32().collect())).ok_or_else(|| {
                        FormatError::Malformed(format!("{name}: cannot read index accessor {}", ia.index()))
                    })?;
                if v.len() != il.count {
                    return Err(FormatError::Malformed(format!(
                        "{name}: index accessor {} yields {} of its {} elements",
                        ia.index(),
                        v.len(),
                        il.count
                    )));
                }
                if let Some(bad) = v.iter().find(|&&i| i as usize >= count) {
                    return Err(FormatError::BadReference(format!(
                        "{name}: index {bad} is out of range (the POSITION accessor has {count} elements)"
                    )));
                }
                v
            }
            None => (0..count as u32).collect(),
        };
        let base = first as u32;
        let mut push = |a: u32, b: u32, c: u32| self.triangles.push([base + a, base + b, base + c]);
        match mode {
            Mode::Triangles => {
                for t in indices.chunks_exact(3) {
                    push(t[0], t[1], t[2]);
                }
                self.leftover_indices += indices.len() % 3;
            }
            Mode::TriangleStrip => {
                // glTF: triangle i is (v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]), keeping a consistent winding.
                for i in 0..indices.len().saturating_sub(2) {
                    let odd = i % 2;
                    push(indices[i], indices[i + 1 + odd], indices[i + 2 - odd]);
                }
            }
            _ => {
                // Fan: triangle i is (v[i + 1], v[i + 2], v[0]).
                for i in 0..indices.len().saturating_sub(2) {
                    push(indices[i + 1], indices[i + 2], indices[0]);
                }
            }
        }
        self.positions.extend(local.iter().map(|p| world.transform_point3(DVec3::from_array(p.map(f64::from)))));
        let normal = match primitive.get(&gltf::Semantic::Normals) {
            Some(na) => {
                let nl = check_accessor(&na, self.buffers)?;
                if nl.float_vec3 && nl.count == count {
                    self.accessors.insert(na.index(), nl);
                    Some(na.index())
                } else {
                    self.unwritable_normals += 1;
                    None
                }
            }
            None => None,
        };
        self.accessors.insert(accessor.index(), layout);
        self.instances.push(Instance {
            node,
            mesh,
            primitive: primitive.index(),
            first,
            count,
            world,
            position: accessor.index(),
            normal,
        });
        Ok(())
    }
}
