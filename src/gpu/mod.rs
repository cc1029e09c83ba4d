//! The GPU path itself, through wgpu (cargo feature `gpu`): the same `Scene` and the same
//! geometry code (stage 1, culling, cloud layout) as the CPU renderer, drawn by WGSL ports
//! of the shaders (`ocean.wgsl`, `cloud.wgsl`, noise in `common.wgsl`) into an offscreen
//! target, read back as an [`Image`].
//!
//! GPU state is what SCENE.md gives: depth test `less` with writes for opaque draws, the
//! background first, the report's clouds blended `src * a + dst * (1 - a)` after the opaque
//! draws without depth writes and with back faces culled, multisampling at the scene's
//! sample count. Lightning is not ported: such scenes are refused with a clear error.

use crate::geometry::ocean::OceanGrid;
use crate::pipeline::Indices;
use crate::render::{Culling, Geometry};
use crate::scene::{CloudModel, FoamModel, Scene, ShadingModel};
use crate::shaders::background::BackgroundUniforms;
use crate::shaders::cloud::CloudFragmentUniforms;
use crate::shaders::cloud_report::CloudReportUniforms;
use crate::shaders::ocean_fragment::OceanFragmentUniforms;
use crate::{Error, Image};
use glam::{Mat3, Mat4, Vec3, Vec4};
use std::time::{Duration, Instant};
use wgpu::util::DeviceExt;

/// Which adapter rendered, and how long each part took.
#[derive(Clone, Debug)]
pub struct GpuFrame {
    pub image: Image,
    /// Adapter name, driver and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits), Mesa 22.3.6 (Vulkan)`.
    pub adapter: String,
    /// Geometry on the CPU, device set-up, upload, draw and read-back.
    pub times: Vec<(&'static str, Duration)>,
}

/// Slots of the uniform block (`common.wgsl`): one array of `vec4`, so no layout rules to
/// get wrong.
const SLOTS: usize = 72;

fn put3(u: &mut [Vec4], i: usize, v: Vec3, w: f32) {
    u[i] = v.extend(w);
}

fn put_mat4(u: &mut [Vec4], i: usize, m: Mat4) {
    u[i..i + 4].copy_from_slice(&[m.x_axis, m.y_axis, m.z_axis, m.w_axis]);
}

/// The uniform block of `scene` (see the slot comments in the WGSL files).
fn uniforms(scene: &Scene, geo: &Geometry) -> Vec<Vec4> {
    let mut u = vec![Vec4::ZERO; SLOTS];
    let (view, proj) = (geo.camera.view, geo.camera.proj);
    put_mat4(&mut u, 0, view);
    put_mat4(&mut u, 4, proj);
    let nm = Mat3::from_mat4(view);
    put3(&mut u, 8, nm.x_axis, 0.0);
    put3(&mut u, 9, nm.y_axis, 0.0);
    put3(&mut u, 10, nm.z_axis, 0.0);
    put_mat4(&mut u, 11, view.inverse());
    let w = &scene.waves;
    let integer = scene.noise.hash == crate::noise::HashMode::Integer;
    u[15] = Vec4::new(
        scene.time,
        scene.ocean.chop,
        integer as u32 as f32,
        w.amplitude.len() as f32,
    );
    for i in 0..w.amplitude.len() {
        u[16 + i] = Vec4::new(w.amplitude[i], w.wavelength[i], w.speed[i], 0.0);
        u[32 + i] = Vec4::new(w.direction[i][0], w.direction[i][1], 0.0, 0.0);
    }
    let o = OceanFragmentUniforms::new(scene, view);
    put3(
        &mut u,
        48,
        o.light_pos,
        (o.model == ShadingModel::Report) as u32 as f32,
    );
    put3(&mut u, 49, o.light_color, o.ambient);
    put3(&mut u, 50, o.deep, o.specular);
    put3(&mut u, 51, o.shallow, o.shininess);
    u[52] = Vec4::new(o.fresnel[0], o.fresnel[1], o.sky_mix, o.far_mute);
    put3(
        &mut u,
        53,
        o.sky,
        (o.foam_model == FoamModel::Streaks) as u32 as f32,
    );
    u[54] = Vec4::new(o.distance[0], o.distance[1], o.crest_height, o.crest_range);
    put3(&mut u, 55, o.foam_color, o.crest_strength);
    u[56] = Vec4::new(
        o.noise_scale,
        o.noise_speed,
        o.steepness_threshold,
        o.steepness_gain,
    );
    put3(&mut u, 57, o.fog_color, o.foam_max);
    u[58] = Vec4::new(o.fog_density, o.fog_scale, o.fog_max, 0.0);
    let st = &o.streaks;
    u[59] = Vec4::new(st.slope[0], st.slope[1], st.height[0], st.height[1]);
    u[60] = Vec4::new(st.noise[0], st.noise[1], st.scale[0], st.scale[1]);
    u[61] = Vec4::new(st.direction.x, st.direction.y, st.speed, st.strength);
    let c = CloudFragmentUniforms::new(scene, view);
    put3(&mut u, 62, c.light_pos, c.ambient);
    put3(&mut u, 63, c.light_color, c.specular);
    put3(&mut u, 64, c.color, c.shininess);
    let r = CloudReportUniforms::new(scene, view);
    put3(&mut u, 65, r.light_dir, r.noise_scale);
    put3(&mut u, 66, r.core, r.octaves as f32);
    put3(&mut u, 67, r.storm, r.rim);
    u[68] = Vec4::new(r.density[0], r.density[1], r.directional, r.edge);
    u[69] = Vec4::new(r.alpha[0], r.alpha[1], 0.0, 0.0);
    let b = BackgroundUniforms::new(&scene.background, scene.frame.height);
    put3(&mut u, 70, b.top, b.height as f32);
    put3(&mut u, 71, b.bottom, 0.0);
    u
}

fn bytes_f32(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn bytes_u32(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// The ocean's stage-1 vertices (stored spans) and the triangles the CPU renderer keeps
/// (those touching a culled vertex are dropped, as the CPU culls them).
fn ocean_buffers(grid: &OceanGrid) -> (Vec<f32>, Vec<u32>) {
    let heights = grid.heights();
    let mut pos = Vec::with_capacity(grid.stored_count() * 3);
    for (z, span) in grid.spans.iter().enumerate() {
        for (k, x) in (span.lo..span.hi).enumerate() {
            pos.extend_from_slice(&[
                grid.coord(x),
                heights[span.offset as usize + k],
                grid.row_coord(z),
            ]);
        }
    }
    let sentinel = grid.stored_count() as u32;
    let n = grid.triangle_count();
    let mut idx = Vec::with_capacity(n * 3);
    let mut batch = [[0u32; 3]; 256];
    for b0 in (0..n).step_by(256) {
        let batch = &mut batch[..(n - b0).min(256)];
        grid.fill(b0, batch);
        for t in batch.iter() {
            if t.iter().all(|&i| i < sentinel) {
                idx.extend_from_slice(t);
            }
        }
    }
    (pos, idx)
}

fn gpu_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Invalid(format!("gpu backend: {what}: {e}"))
}

/// Renders `scene` on the first adapter wgpu finds (on a machine without a GPU, Mesa's
/// lavapipe). Refuses scenes with lightning, and sample counts the adapter cannot do.
pub fn render(scene: &Scene) -> Result<GpuFrame, Error> {
    scene.validate()?;
    if scene.lightning.enabled {
        return Err(Error::Invalid(
            "gpu backend: lightning is not ported to WGSL yet; render it with the cpu backend"
                .into(),
        ));
    }
    if scene.frame.supersample != 1 {
        return Err(Error::Invalid(
            "gpu backend: frame.supersample must be 1 (use frame.samples)".into(),
        ));
    }
    let mut times = Vec::new();
    let t = Instant::now();
    // The GPU draws the whole mesh: the enclosure test assumes this crate's depth test.
    let geo = Geometry::build_with(scene, Culling::Outside);
    let (ocean_pos, ocean_idx) = ocean_buffers(&geo.grid);
    let clouds = &geo.clouds;
    let mut cloud_vtx = Vec::with_capacity(clouds.vertex_count() * 6);
    for i in 0..clouds.vertex_count() {
        let (p, n) = clouds.vertex(i);
        cloud_vtx.extend_from_slice(&[p.x, p.y, p.z, n.x, n.y, n.z]);
    }
    let mut cloud_idx = Vec::with_capacity(clouds.triangle_count() * 3);
    for k in 0..clouds.triangle_count() {
        cloud_idx.extend_from_slice(&clouds.triangle(k));
    }
    let u = uniforms(scene, &geo);
    times.push(("geometry", t.elapsed()));

    let t = Instant::now();
    // WGPU_BACKEND (vulkan, gl, ...) and the other WGPU_* variables pick what to try.
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        ..Default::default()
    }))
    .map_err(|e| {
        gpu_err(
            "no adapter (on a machine without a GPU install Mesa's lavapipe: apt-get install mesa-vulkan-drivers libvulkan1)",
            e,
        )
    })?;
    let info = adapter.get_info();
    let adapter_name = format!(
        "{}, {} {} ({:?}, {:?})",
        info.name, info.driver, info.driver_info, info.backend, info.device_type
    );
    let limits = adapter.limits();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("stormsea"),
        required_limits: limits.clone(),
        ..Default::default()
    }))
    .map_err(|e| gpu_err("cannot open the device", e))?;
    let (w, h) = (scene.frame.width, scene.frame.height);
    let max = limits.max_texture_dimension_2d;
    if w > max || h > max {
        return Err(gpu_err(
            "frame size",
            format!("{w}x{h} exceeds the adapter's {max}x{max}"),
        ));
    }
    let samples = scene.frame.samples;
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let flags = adapter.get_texture_format_features(format).flags;
    if !flags.sample_count_supported(samples) {
        return Err(gpu_err(
            "frame.samples",
            format!("the adapter cannot render {samples} samples per pixel"),
        ));
    }
    times.push(("device", t.elapsed()));

    let t = Instant::now();
    let ubytes = bytes_f32(&u.iter().flat_map(|v| v.to_array()).collect::<Vec<_>>());
    let ubuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("uniforms"),
        contents: &ubytes,
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let vbuf = |label, data: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: data,
            usage,
        })
    };
    let ocean_v = vbuf(
        "ocean vertices",
        &bytes_f32(&ocean_pos),
        wgpu::BufferUsages::VERTEX,
    );
    let ocean_i = vbuf(
        "ocean indices",
        &bytes_u32(&ocean_idx),
        wgpu::BufferUsages::INDEX,
    );
    // Empty buffers are not allowed: a degenerate triangle stands in.
    let cloud_vb = if cloud_vtx.is_empty() {
        vec![0.0; 6]
    } else {
        cloud_vtx
    };
    let cloud_ib = if cloud_idx.is_empty() {
        vec![0; 3]
    } else {
        cloud_idx.clone()
    };
    let cloud_v = vbuf(
        "cloud vertices",
        &bytes_f32(&cloud_vb),
        wgpu::BufferUsages::VERTEX,
    );
    let cloud_i = vbuf(
        "cloud indices",
        &bytes_u32(&cloud_ib),
        wgpu::BufferUsages::INDEX,
    );

    let common = include_str!("common.wgsl");
    let module = |label, src: &str| {
        device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(format!("{common}\n{src}").into()),
        })
    };
    let ocean_sm = module("ocean.wgsl", include_str!("ocean.wgsl"));
    let cloud_sm = module("cloud.wgsl", include_str!("cloud.wgsl"));
    let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("uniforms"),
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
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("uniforms"),
        layout: &bgl,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: ubuf.as_entire_binding(),
        }],
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("stormsea"),
        bind_group_layouts: &[Some(&bgl)],
        immediate_size: 0,
    });
    let depth_format = wgpu::TextureFormat::Depth32Float;
    let pipeline = |label,
                    sm: &wgpu::ShaderModule,
                    vs,
                    fs,
                    buffers: &[Option<wgpu::VertexBufferLayout>],
                    depth: (bool, wgpu::CompareFunction),
                    blend: Option<wgpu::BlendState>,
                    cull: Option<wgpu::Face>| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: sm,
                entry_point: Some(vs),
                compilation_options: Default::default(),
                buffers,
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: cull,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: depth_format,
                depth_write_enabled: Some(depth.0),
                depth_compare: Some(depth.1),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: samples,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: sm,
                entry_point: Some(fs),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    let ocean_layout = wgpu::VertexBufferLayout {
        array_stride: 12,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3],
    };
    let cloud_layout = wgpu::VertexBufferLayout {
        array_stride: 24,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
    };
    let less = (true, wgpu::CompareFunction::Less);
    let bg_pipe = pipeline(
        "background",
        &cloud_sm,
        "vs_background",
        "fs_background",
        &[],
        (false, wgpu::CompareFunction::Always),
        None,
        None,
    );
    let ocean_pipe = pipeline(
        "ocean",
        &ocean_sm,
        "vs_ocean",
        "fs_ocean",
        &[Some(ocean_layout)],
        less,
        None,
        None,
    );
    let cloud_pipe = match scene.clouds.model {
        CloudModel::Phong => pipeline(
            "clouds (Phong)",
            &cloud_sm,
            "vs_cloud",
            "fs_cloud_phong",
            &[Some(cloud_layout.clone())],
            less,
            None,
            None,
        ),
        CloudModel::Report => pipeline(
            "clouds (report)",
            &cloud_sm,
            "vs_cloud",
            "fs_cloud_report",
            &[Some(cloud_layout.clone())],
            (false, wgpu::CompareFunction::Less),
            Some(wgpu::BlendState {
                color: wgpu::BlendComponent {
                    src_factor: wgpu::BlendFactor::SrcAlpha,
                    dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                    operation: wgpu::BlendOperation::Add,
                },
                alpha: wgpu::BlendComponent::OVER,
            }),
            Some(wgpu::Face::Back),
        ),
    };

    let extent = wgpu::Extent3d {
        width: w,
        height: h,
        depth_or_array_layers: 1,
    };
    let texture = |label, format, samples, usage| {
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
    let resolved = texture(
        "frame",
        format,
        1,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let msaa = (samples > 1).then(|| {
        texture(
            "frame (multisampled)",
            format,
            samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
    });
    let depth = texture(
        "depth",
        depth_format,
        samples,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
    );
    let resolved_view = resolved.create_view(&Default::default());
    let msaa_view = msaa.as_ref().map(|t| t.create_view(&Default::default()));
    let depth_view = depth.create_view(&Default::default());
    let row =
        (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read-back"),
        size: row as u64 * h as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    times.push(("upload", t.elapsed()));

    let t = Instant::now();
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let (view, resolve) = match &msaa_view {
            Some(m) => (m, Some(&resolved_view)),
            None => (&resolved_view, None),
        };
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &bind, &[]);
        pass.set_pipeline(&bg_pipe);
        pass.draw(0..3, 0..1);
        pass.set_pipeline(&ocean_pipe);
        pass.set_vertex_buffer(0, ocean_v.slice(..));
        pass.set_index_buffer(ocean_i.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..ocean_idx.len() as u32, 0, 0..1);
        if !cloud_idx.is_empty() {
            pass.set_pipeline(&cloud_pipe);
            pass.set_vertex_buffer(0, cloud_v.slice(..));
            pass.set_index_buffer(cloud_i.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..cloud_idx.len() as u32, 0, 0..1);
        }
    }
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &resolved,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        extent,
    );
    queue.submit([enc.finish()]);
    let slice = readback.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .map_err(|e| gpu_err("waiting for the frame", e))?;
    times.push(("draw", t.elapsed()));

    let t = Instant::now();
    let mapped = slice
        .get_mapped_range()
        .map_err(|e| gpu_err("reading the frame back", e))?;
    let mut data = Vec::with_capacity(w as usize * h as usize * 3);
    for y in 0..h as usize {
        let line = &mapped[y * row as usize..y * row as usize + w as usize * 4];
        for px in line.chunks_exact(4) {
            data.extend_from_slice(&px[..3]);
        }
    }
    drop(mapped);
    readback.unmap();
    times.push(("read-back", t.elapsed()));
    Ok(GpuFrame {
        image: Image {
            width: w,
            height: h,
            data,
        },
        adapter: adapter_name,
        times,
    })
}
