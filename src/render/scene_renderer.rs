//! The viewport's pipelines, buffers and render targets.

use std::sync::Arc;

use wgpu::util::DeviceExt;

use super::frame_uniforms::FrameUniforms;
use super::line_instance::{LineData, LineInstance};
use super::mesh_data::{MeshData, MeshVertex};
use super::scene_frame::SceneFrame;

/// Colour format of the scene texture (display values, no sRGB conversion).
const SCENE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format of the scene.
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The scene's textures at one size.
struct Targets {
    size: [u32; 2],
    /// Multisampled colour (absent without MSAA: then `resolved` is drawn into directly).
    msaa: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    blit_group: wgpu::BindGroup,
}

/// GPU copy of a line layer.
struct LineBuffer {
    buffer: wgpu::Buffer,
    count: u32,
}

/// GPU copy of the mesh.
struct MeshBuffers {
    generation: u64,
    topology_generation: u64,
    vertices: wgpu::Buffer,
    vertex_count: usize,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// Draws a [`SceneFrame`] into its own textures and copies the result into a host render pass.
///
/// Created once per device; it keeps the last uploaded mesh and line layers and uploads again only what a
/// frame's generation numbers say has changed, so a still frame costs no transfers.
pub struct SceneRenderer {
    sample_count: u32,
    uniforms: wgpu::Buffer,
    frame_group: wgpu::BindGroup,
    mesh_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    blit_pipeline: wgpu::RenderPipeline,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    targets: Option<Targets>,
    mesh: Option<MeshBuffers>,
    origin_world: glam::DVec3,
    /// Uploaded line layers by generation (unique per [`LineData`]), so reordering layers uploads nothing.
    lines: std::collections::HashMap<u64, LineBuffer>,
    /// The generations drawn this frame, in order.
    line_order: Vec<u64>,
}

/// A pipeline of the scene pass: one vertex buffer, depth-tested and depth-writing, into the scene texture.
fn scene_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    label: &str,
    buffer: wgpu::VertexBufferLayout<'_>,
    blend: Option<wgpu::BlendState>,
    sample_count: u32,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(buffer)],
        },
        primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState { count: sample_count, mask: !0, alpha_to_coverage_enabled: false },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: SCENE_FORMAT,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn shader(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

impl SceneRenderer {
    /// Builds the pipelines. `output_format` is the format of the pass the scene is copied into;
    /// `sample_count` is the MSAA level (1 or 4; see [`SceneRenderer::best_sample_count`]).
    pub fn new(device: &wgpu::Device, output_format: wgpu::TextureFormat, sample_count: u32) -> Self {
        // WGSL has no includes: the frame uniforms are prepended to both scene shaders.
        let mesh_shader = shader(
            device,
            "sheen mesh",
            concat!(include_str!("../../shaders/frame.wgsl"), include_str!("../../shaders/mesh.wgsl")),
        );
        let line_shader = shader(
            device,
            "sheen lines",
            concat!(include_str!("../../shaders/frame.wgsl"), include_str!("../../shaders/lines.wgsl")),
        );
        let blit_shader = shader(device, "sheen blit", include_str!("../../shaders/blit.wgsl"));

        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sheen frame uniforms"),
            size: std::mem::size_of::<FrameUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sheen frame"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let frame_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sheen frame"),
            layout: &frame_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }],
        });
        let scene_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sheen scene"),
            bind_group_layouts: &[Some(&frame_layout)],
            immediate_size: 0,
        });
        let mesh_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32, 3 => Float32];
        let mesh_pipeline = scene_pipeline(
            device,
            &scene_layout,
            &mesh_shader,
            "sheen mesh",
            wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<MeshVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &mesh_attributes,
            },
            None,
            sample_count,
        );
        let line_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x2];
        let line_pipeline = scene_pipeline(
            device,
            &scene_layout,
            &line_shader,
            "sheen lines",
            wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<LineInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &line_attributes,
            },
            Some(wgpu::BlendState::ALPHA_BLENDING),
            sample_count,
        );

        let blit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sheen blit"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let blit_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sheen blit"),
            bind_group_layouts: &[Some(&blit_layout)],
            immediate_size: 0,
        });
        // An sRGB host target converts on write, so hand it linear values.
        let blit_entry = if output_format.is_srgb() { "fs_to_linear" } else { "fs_main" };
        let blit_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("sheen blit"),
            layout: Some(&blit_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &blit_shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &blit_shader,
                entry_point: Some(blit_entry),
                compilation_options: Default::default(),
                targets: &[Some(output_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("sheen blit"),
            mag_filter: wgpu::FilterMode::Nearest,
            min_filter: wgpu::FilterMode::Nearest,
            ..Default::default()
        });
        Self {
            sample_count,
            uniforms,
            frame_group,
            mesh_pipeline,
            line_pipeline,
            blit_pipeline,
            blit_layout,
            sampler,
            targets: None,
            mesh: None,
            origin_world: glam::DVec3::ZERO,
            lines: std::collections::HashMap::new(),
            line_order: Vec::new(),
        }
    }

    /// The MSAA level to use on `adapter`: 4 where both scene formats support it, else 1.
    pub fn best_sample_count(adapter: &wgpu::Adapter) -> u32 {
        let ok =
            |format: wgpu::TextureFormat| adapter.get_texture_format_features(format).flags.sample_count_supported(4);
        if ok(SCENE_FORMAT) && ok(DEPTH_FORMAT) {
            4
        } else {
            1
        }
    }

    /// The MSAA level in use.
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    /// The resolved scene texture of the last [`SceneRenderer::render`] (for read-back), if any.
    pub fn scene_texture(&self) -> Option<&wgpu::Texture> {
        self.targets.as_ref().map(|t| &t.resolved)
    }

    fn ensure_targets(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        if self.targets.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let extent = wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 };
        let texture = |label: &str, format: wgpu::TextureFormat, samples: u32, usage: wgpu::TextureUsages| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let msaa = (self.sample_count > 1).then(|| {
            texture("sheen scene msaa", SCENE_FORMAT, self.sample_count, attachment).create_view(&Default::default())
        });
        let depth =
            texture("sheen depth", DEPTH_FORMAT, self.sample_count, attachment).create_view(&Default::default());
        let resolved = texture(
            "sheen scene",
            SCENE_FORMAT,
            1,
            attachment | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        let resolved_view = resolved.create_view(&Default::default());
        let blit_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sheen blit"),
            layout: &self.blit_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&resolved_view) },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.sampler) },
            ],
        });
        self.targets = Some(Targets { size, msaa, depth, resolved, resolved_view, blit_group });
    }

    fn upload_mesh(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, mesh: &MeshData) {
        self.origin_world = mesh.origin_world;
        if let Some(gpu) = &mut self.mesh {
            if gpu.topology_generation == mesh.topology_generation && gpu.vertex_count == mesh.vertices.len() {
                if gpu.generation != mesh.generation {
                    queue.write_buffer(&gpu.vertices, 0, bytemuck::cast_slice(&mesh.vertices));
                    gpu.generation = mesh.generation;
                }
                return;
            }
        }
        if mesh.vertices.is_empty() || mesh.indices.is_empty() {
            self.mesh = None;
            return;
        }
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sheen mesh vertices"),
            contents: bytemuck::cast_slice(&mesh.vertices),
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sheen mesh indices"),
            contents: bytemuck::cast_slice(&mesh.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        self.mesh = Some(MeshBuffers {
            generation: mesh.generation,
            topology_generation: mesh.topology_generation,
            vertices,
            vertex_count: mesh.vertices.len(),
            indices,
            index_count: mesh.indices.len() as u32,
        });
    }

    fn upload_lines(&mut self, device: &wgpu::Device, layers: &[Arc<LineData>]) {
        self.line_order.clear();
        for data in layers {
            if data.instances.is_empty() {
                continue;
            }
            self.line_order.push(data.generation);
            self.lines.entry(data.generation).or_insert_with(|| LineBuffer {
                buffer: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("sheen lines"),
                    contents: bytemuck::cast_slice(&data.instances),
                    usage: wgpu::BufferUsages::VERTEX,
                }),
                count: data.instances.len() as u32,
            });
        }
        let order = &self.line_order;
        self.lines.retain(|generation, _| order.contains(generation));
    }

    /// Uploads what changed and draws `frame` into the scene texture of `size` pixels (clamped to at least
    /// one pixel), recording into `encoder`.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        size: [u32; 2],
        frame: &SceneFrame,
    ) {
        let limit = device.limits().max_texture_dimension_2d;
        let size = [size[0].clamp(1, limit), size[1].clamp(1, limit)];
        self.ensure_targets(device, size);
        match &frame.mesh {
            Some(mesh) => self.upload_mesh(device, queue, mesh),
            None => self.mesh = None,
        }
        self.upload_lines(device, &frame.layers);
        let uniforms = FrameUniforms::new(frame, self.origin_world, size[0], size[1]);
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));
        let Some(targets) = &self.targets else { return };
        let [r, g, b] = frame.display.background;
        let (view, resolve_target) = match &targets.msaa {
            Some(msaa) => (msaa, Some(&targets.resolved_view)),
            None => (&targets.resolved_view, None),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("sheen scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r: r.into(), g: g.into(), b: b.into(), a: 1.0 }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.frame_group, &[]);
        if let Some(mesh) = &self.mesh {
            pass.set_pipeline(&self.mesh_pipeline);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, 0..1);
        }
        pass.set_pipeline(&self.line_pipeline);
        for generation in &self.line_order {
            if let Some(layer) = self.lines.get(generation) {
                pass.set_vertex_buffer(0, layer.buffer.slice(..));
                pass.draw(0..6, 0..layer.count);
            }
        }
    }

    /// Copies the last rendered scene into `pass` (the host's, of the output format given at creation).
    pub fn blit(&self, pass: &mut wgpu::RenderPass<'_>) {
        if let Some(targets) = &self.targets {
            pass.set_pipeline(&self.blit_pipeline);
            pass.set_bind_group(0, &targets.blit_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}
