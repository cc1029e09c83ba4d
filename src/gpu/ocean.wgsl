// ocean.vert and ocean.frag (SCENE.md; the Rust originals are src/shaders/ocean_vertex.rs
// and src/shaders/ocean_fragment.rs, which these follow line by line). Lightning is not
// ported (the backend refuses scenes with it).

struct OceanOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) view_pos: vec3<f32>,
    @location(1) view_normal: vec3<f32>,
    @location(2) wave_height: f32,
};

const TAU: f32 = 6.2831855;

@vertex
fn vs_ocean(@location(0) p: vec3<f32>) -> OceanOut {
    let t = u.v[15].x;
    let chop_scale = u.v[15].y;
    let waves = i32(u.v[15].w);
    let x = p.x;
    let z = p.z;
    let s = smooth_noise(p.xz * 0.003);
    let steep = 0.15 + 0.1 * smooth_noise(p.xz * 0.008);
    var o = p;
    var tangent = vec3<f32>(1.0, 0.0, 0.0);
    var binormal = vec3<f32>(0.0, 0.0, 1.0);
    for (var i = 0; i < waves; i++) {
        let fi = f32(i);
        let w = u.v[16 + i];
        let d = u.v[32 + i].xy;
        let lambda = w.y * (0.85 + 0.3 * smooth_noise(p.xz * 0.005 + vec2<f32>(10.0 * fi)));
        let k = TAU / lambda;
        let speed = w.z * (0.95 + 0.1 * s);
        let phase = smooth_noise(vec2<f32>(0.1 * fi, s)) * TAU;
        let angle = smooth_noise(p.xz * 0.008 + vec2<f32>(fi)) * 0.15;
        let sa = sin(angle);
        let ca = cos(angle);
        let dir = normalize(vec2<f32>(d.x * ca - d.y * sa, d.x * sa + d.y * ca));
        let a = w.x * (0.9 + 0.2 * smooth_noise(p.xz * 0.006 + vec2<f32>(5.0 * fi)));
        let theta = k * dot(dir, vec2<f32>(x, z)) - speed * t + phase;
        let q = steep / (k * a * 5.0);
        let sn = sin(theta);
        let cs = cos(theta);
        o.x += q * a * dir.x * cs;
        o.z += q * a * dir.y * cs;
        o.y += a * sn;
        let wa = k * a;
        tangent += vec3<f32>(-q * dir.x * dir.x * wa * sn, dir.x * wa * cs, -q * dir.x * dir.y * wa * sn);
        binormal += vec3<f32>(-q * dir.x * dir.y * wa * sn, dir.y * wa * cs, -q * dir.y * dir.y * wa * sn);
    }
    if (chop_scale != 0.0) {
        let wv = 0.85 * x + 0.52 * z;
        let chop = 0.4 * sin(0.2 * wv - 14.0 * t + smooth_noise(p.xz * 0.12))
            + 0.2 * sin(0.35 * wv - 18.0 * t + smooth_noise(p.xz * 0.18))
            + 0.1 * sin(0.5 * (0.9 * x + 0.5 * z) - 22.0 * t);
        o.y += chop_scale * chop;
    }
    let normal = normalize(cross(binormal, tangent));
    let view_pos = (mat4_at(0) * vec4<f32>(o, 1.0)).xyz;
    var out: OceanOut;
    out.clip = gl_to_wgpu(mat4_at(4) * vec4<f32>(view_pos, 1.0));
    out.view_pos = view_pos;
    out.view_normal = mat3_at(8) * normal;
    out.wave_height = o.y;
    return out;
}

// GL clip space (z in -w..w) to WebGPU's (z in 0..w): the same window depth z_ndc/2 + 1/2.
fn gl_to_wgpu(c: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(c.x, c.y, (c.z + c.w) * 0.5, c.w);
}

fn streak_foam(v: OceanOut) -> f32 {
    let inv_view = mat4_at(11);
    let n = unit_or_zero(mat3x3<f32>(inv_view[0].xyz, inv_view[1].xyz, inv_view[2].xyz) * v.view_normal);
    let world = (inv_view * vec4<f32>(v.view_pos, 1.0)).xyz;
    let st0 = u.v[59];
    let st1 = u.v[60];
    let st2 = u.v[61];
    let slope = smoothstep_(st0.x, st0.y, 1.0 - n.y);
    let crest = smoothstep_(st0.z, st0.w, v.wave_height);
    if (slope * crest == 0.0) {
        return 0.0;
    }
    let p = world.xz;
    let d = st2.xy;
    let along = dot(p, d);
    let across = dot(p, vec2<f32>(-d.y, d.x));
    let q = vec2<f32>(along * st1.z - st2.z * u.v[15].x, across * st1.w);
    let streak = smoothstep_(st1.x, st1.y, fbm(q));
    return st2.w * slope * crest * streak;
}

@fragment
fn fs_ocean(v: OceanOut) -> @location(0) vec4<f32> {
    let t = u.v[15].x;
    let report = u.v[48].w > 0.5;
    let light_pos = u.v[48].xyz;
    let light_color = u.v[49].xyz;
    let ambient_k = u.v[49].w;
    let deep = u.v[50].xyz;
    let specular_k = u.v[50].w;
    let shallow = u.v[51].xyz;
    let shininess = u.v[51].w;
    let fr = u.v[52];
    let sky = u.v[53].xyz;
    let streaks_model = u.v[53].w > 0.5;
    let dist_crest = u.v[54];
    let foam_color = u.v[55].xyz;
    let crest_strength = u.v[55].w;
    let foam_k = u.v[56];
    let fog_color = u.v[57].xyz;
    let foam_max = u.v[57].w;
    let fog_k = u.v[58];

    let pos = v.view_pos;
    let n = unit_or_zero(v.view_normal);
    let view = unit_or_zero(-pos);
    let l = unit_or_zero(light_pos - pos);
    let h = unit_or_zero(l + view);
    let dist = length(pos);
    var df = 1.0;
    if (report) {
        df = 1.0 - smoothstep_(dist_crest.x, dist_crest.y, dist);
    }
    let ambient = ambient_k * light_color * df;
    let diffuse = max(dot(n, l), 0.0) * light_color;
    let specular = specular_k * pow(max(dot(n, h), 0.0), shininess) * light_color * df;
    let fresnel = mix(fr.x, fr.y, pow(1.0 - max(dot(n, view), 0.0), 4.0)) * df;

    let depth_factor = clamp((v.wave_height + 25.0) / 50.0, 0.0, 1.0);
    var water = mix(deep, shallow, depth_factor);
    if (report) {
        water = mix(water, fog_color, fr.w * (1.0 - df));
    }
    var crest_foam = 0.0;
    var streaks = 0.0;
    if (streaks_model) {
        streaks = streak_foam(v);
    } else if (v.wave_height > dist_crest.z) {
        let p = pos.xz * foam_k.x + vec2<f32>(foam_k.y * t);
        crest_foam = (v.wave_height - dist_crest.z) / dist_crest.w * fbm(p) * crest_strength;
    }
    // Fine derivatives, as GLSL's dFdx/dFdy on the 2x2 quad.
    let steepness = 0.5 * length(vec2<f32>(dpdxFine(v.wave_height), dpdyFine(v.wave_height)));
    var foam = max(crest_foam, streaks);
    if (!streaks_model && steepness > foam_k.z) {
        foam = max(foam, (steepness - foam_k.z) * foam_k.w);
    }
    foam = clamp(foam, 0.0, foam_max);
    let fog = clamp(dist * fog_k.x * fog_k.y, 0.0, fog_k.z);

    var lit = water * (ambient + diffuse) + specular;
    lit = mix(lit, sky, fr.z * fresnel);
    let color = mix(lit, foam_color, foam);
    return vec4<f32>(mix(color, fog_color, fog), 1.0);
}
