// cloud_light.vert, cloud_light.frag (Phong, opaque) and the report's cloud shader (C.5,
// blended), as src/shaders/cloud.rs and src/shaders/cloud_report.rs.

struct CloudOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) view_pos: vec3<f32>,
    @location(1) view_normal: vec3<f32>,
};

@vertex
fn vs_cloud(@location(0) p: vec3<f32>, @location(1) normal: vec3<f32>) -> CloudOut {
    let view_pos = (mat4_at(0) * vec4<f32>(p, 1.0)).xyz;
    var out: CloudOut;
    let c = mat4_at(4) * vec4<f32>(view_pos, 1.0);
    out.clip = vec4<f32>(c.x, c.y, (c.z + c.w) * 0.5, c.w);
    out.view_pos = view_pos;
    out.view_normal = mat3_at(8) * normal;
    return out;
}

@fragment
fn fs_cloud_phong(v: CloudOut) -> @location(0) vec4<f32> {
    let light_pos = u.v[62].xyz;
    let ambient = u.v[62].w;
    let light_color = u.v[63].xyz;
    let specular_k = u.v[63].w;
    let color = u.v[64].xyz;
    let shininess = u.v[64].w;
    let n = unit_or_zero(v.view_normal);
    let l = unit_or_zero(light_pos - v.view_pos);
    let view = unit_or_zero(-v.view_pos);
    let r = reflect(-l, n);
    let diffuse = max(dot(n, l), 0.0);
    let specular = specular_k * pow(max(dot(view, r), 0.0), shininess);
    return vec4<f32>((ambient + diffuse + specular) * color * light_color, 1.0);
}

fn turbulence(p: vec3<f32>, octaves: i32) -> f32 {
    var sum = 0.0;
    var norm = 0.0;
    var amp = 1.0;
    var q = p;
    for (var i = 0; i < octaves; i++) {
        sum += amp * of_noise3(q);
        norm += amp;
        amp *= 0.5;
        q *= 2.0;
    }
    return sum / norm;
}

@fragment
fn fs_cloud_report(v: CloudOut) -> @location(0) vec4<f32> {
    let light_dir = u.v[65].xyz;
    let noise_scale = u.v[65].w;
    let core = u.v[66].xyz;
    let octaves = i32(u.v[66].w);
    let storm = u.v[67].xyz;
    let rim_k = u.v[67].w;
    let k = u.v[68];
    let alpha = u.v[69].xy;
    // Derivatives first, in uniform control flow. WGSL's dpdy runs down the rows, as
    // stormsea's ddy: the normal is cross(dFdx, -dFdy).
    let ddx = dpdxFine(v.view_pos);
    let ddy = dpdyFine(v.view_pos);
    let world = (mat4_at(11) * vec4<f32>(v.view_pos, 1.0)).xyz;
    let turb = turbulence(world * noise_scale, octaves);
    let density = smoothstep_(k.x, k.y, turb);
    let to_eye = unit_or_zero(-v.view_pos);
    var n = unit_or_zero(cross(ddx, -ddy));
    if (dot(n, to_eye) < 0.0) {
        n = -n;
    }
    let ni = unit_or_zero(v.view_normal);
    let facing = max(dot(ni, to_eye), 0.0);
    let directional = max(dot(n, light_dir), 0.0);
    let rim = pow(1.0 - facing, 3.0);
    let edge = smoothstep_(0.0, k.w, facing);
    let base = mix(core, storm, density);
    let rgb = base * (1.0 + k.z * directional) + storm * (rim_k * rim);
    let a = (alpha.x + (alpha.y - alpha.x) * density) * edge;
    // Straight alpha; the blend state does src * a + dst * (1 - a), clamped to [0, 1] as
    // stormsea's blend pass clamps.
    return vec4<f32>(clamp(rgb, vec3<f32>(0.0), vec3<f32>(1.0)), clamp(a, 0.0, 1.0));
}

struct BackgroundOut {
    @builtin(position) clip: vec4<f32>,
};

// One triangle covering the target, at the far plane; colour by row, as the background
// quad's interpolated vertex colours (src/shaders/background.rs).
@vertex
fn vs_background(@builtin(vertex_index) i: u32) -> BackgroundOut {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    var out: BackgroundOut;
    out.clip = vec4<f32>(xy, 0.0, 1.0);
    return out;
}

@fragment
fn fs_background(v: BackgroundOut) -> @location(0) vec4<f32> {
    let top = u.v[70].xyz;
    let bottom = u.v[71].xyz;
    let t = v.clip.y / u.v[70].w;
    return vec4<f32>(top + (bottom - top) * t, 1.0);
}
