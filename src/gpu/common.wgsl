// Shared by every stormsea WGSL shader: the uniform block (see src/gpu/uniforms.rs for the
// slot of each value) and the noise functions of the GPU path (SCENE.md, "Noise functions").

struct Uniforms {
    v: array<vec4<f32>, 72>,
};
@group(0) @binding(0) var<uniform> u: Uniforms;

fn mat4_at(i: i32) -> mat4x4<f32> {
    return mat4x4<f32>(u.v[i], u.v[i + 1], u.v[i + 2], u.v[i + 3]);
}

fn mat3_at(i: i32) -> mat3x3<f32> {
    return mat3x3<f32>(u.v[i].xyz, u.v[i + 1].xyz, u.v[i + 2].xyz);
}

// glam's normalize_or_zero.
fn unit_or_zero(v: vec3<f32>) -> vec3<f32> {
    let l = length(v);
    if (l > 0.0) {
        return v / l;
    }
    return vec3<f32>(0.0);
}

fn smoothstep_(e0: f32, e1: f32, x: f32) -> f32 {
    // GLSL's smoothstep, with a step at e0 when e0 == e1 (as src/shaders/mod.rs).
    if (e1 <= e0) {
        return select(1.0, 0.0, x < e0);
    }
    let t = clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// The corner hash of the value noise: fract(sin(dot(p, k)) * m), or the integer mixer
// (src/noise/value.rs, corner_hash) when hash_mode is 1.
fn corner_hash(ix: i32, iy: i32, k: vec2<f32>, m: f32, salt: u32) -> f32 {
    if (u.v[15].z > 0.5) {
        var h = (bitcast<u32>(ix) * 0x8da6b343u + bitcast<u32>(iy) * 0xd8163841u) ^ salt;
        h = h ^ (h >> 16u);
        h = h * 0x7feb352du;
        h = h ^ (h >> 15u);
        h = h * 0x846ca68bu;
        h = h ^ (h >> 16u);
        return f32(h >> 8u) * (1.0 / 16777216.0);
    }
    let d = f32(ix) * k.x + f32(iy) * k.y;
    return fract(sin(d) * m);
}

fn value_noise(p: vec2<f32>, k: vec2<f32>, m: f32, salt: u32) -> f32 {
    let i = floor(p);
    let f = p - i;
    let ix = i32(i.x);
    let iy = i32(i.y);
    let a = corner_hash(ix, iy, k, m, salt);
    let b = corner_hash(ix + 1, iy, k, m, salt);
    let c = corner_hash(ix, iy + 1, k, m, salt);
    let d = corner_hash(ix + 1, iy + 1, k, m, salt);
    let uy = f.y * f.y * (3.0 - 2.0 * f.y);
    let ux = f.x * f.x * (3.0 - 2.0 * f.x);
    let l = a + (c - a) * uy;
    let r = b + (d - b) * uy;
    return l + (r - l) * ux;
}

// ocean.vert's smoothNoise.
fn smooth_noise(p: vec2<f32>) -> f32 {
    return value_noise(p, vec2<f32>(12.9898, 78.233), 43758.547, 0x68e31da4u);
}

// ocean.frag's fbm: 4 octaves, amplitude 0.5 halving, frequency doubling.
fn fbm(p0: vec2<f32>) -> f32 {
    var p = p0;
    var sum = 0.0;
    var amp = 0.5;
    for (var i = 0; i < 4; i++) {
        sum += amp * value_noise(p, vec2<f32>(127.1, 311.7), 43758.547, 0xb5297a4du);
        p *= 2.0;
        amp *= 0.5;
    }
    return sum;
}

// ofNoise(x, y, z): Gustavson's SimplexNoise1234 with Perlin's permutation (src/noise/simplex.rs).
var<private> PERM: array<u32, 256> = array<u32, 256>(
    151u, 160u, 137u, 91u, 90u, 15u, 131u, 13u, 201u, 95u, 96u, 53u, 194u, 233u, 7u, 225u,
    140u, 36u, 103u, 30u, 69u, 142u, 8u, 99u, 37u, 240u, 21u, 10u, 23u, 190u, 6u, 148u,
    247u, 120u, 234u, 75u, 0u, 26u, 197u, 62u, 94u, 252u, 219u, 203u, 117u, 35u, 11u, 32u,
    57u, 177u, 33u, 88u, 237u, 149u, 56u, 87u, 174u, 20u, 125u, 136u, 171u, 168u, 68u, 175u,
    74u, 165u, 71u, 134u, 139u, 48u, 27u, 166u, 77u, 146u, 158u, 231u, 83u, 111u, 229u, 122u,
    60u, 211u, 133u, 230u, 220u, 105u, 92u, 41u, 55u, 46u, 245u, 40u, 244u, 102u, 143u, 54u,
    65u, 25u, 63u, 161u, 1u, 216u, 80u, 73u, 209u, 76u, 132u, 187u, 208u, 89u, 18u, 169u,
    200u, 196u, 135u, 130u, 116u, 188u, 159u, 86u, 164u, 100u, 109u, 198u, 173u, 186u, 3u, 64u,
    52u, 217u, 226u, 250u, 124u, 123u, 5u, 202u, 38u, 147u, 118u, 126u, 255u, 82u, 85u, 212u,
    207u, 206u, 59u, 227u, 47u, 16u, 58u, 17u, 182u, 189u, 28u, 42u, 223u, 183u, 170u, 213u,
    119u, 248u, 152u, 2u, 44u, 154u, 163u, 70u, 221u, 153u, 101u, 155u, 167u, 43u, 172u, 9u,
    129u, 22u, 39u, 253u, 19u, 98u, 108u, 110u, 79u, 113u, 224u, 232u, 178u, 185u, 112u, 104u,
    218u, 246u, 97u, 228u, 251u, 34u, 242u, 193u, 238u, 210u, 144u, 12u, 191u, 179u, 162u, 241u,
    81u, 51u, 145u, 235u, 249u, 14u, 239u, 107u, 49u, 192u, 214u, 31u, 181u, 199u, 106u, 157u,
    184u, 84u, 204u, 176u, 115u, 121u, 50u, 45u, 127u, 4u, 150u, 254u, 138u, 236u, 205u, 93u,
    222u, 114u, 67u, 29u, 24u, 72u, 243u, 141u, 128u, 195u, 78u, 66u, 215u, 61u, 156u, 180u
);

fn perm(i: i32) -> i32 {
    return i32(PERM[u32(i & 255)]);
}

fn grad3(hash: i32, x: f32, y: f32, z: f32) -> f32 {
    let h = hash & 15;
    let uu = select(y, x, h < 8);
    var vv = z;
    if (h < 4) {
        vv = y;
    } else if (h == 12 || h == 14) {
        vv = x;
    }
    return select(uu, -uu, (h & 1) != 0) + select(vv, -vv, (h & 2) != 0);
}

fn simplex_corner(h: i32, x: f32, y: f32, z: f32) -> f32 {
    let t = 0.6 - x * x - y * y - z * z;
    if (t < 0.0) {
        return 0.0;
    }
    let t2 = t * t;
    return t2 * t2 * grad3(h, x, y, z);
}

fn simplex3(x: f32, y: f32, z: f32) -> f32 {
    let F3 = 0.33333334;
    let G3 = 0.16666667;
    let s = (x + y + z) * F3;
    let i = floor(x + s);
    let j = floor(y + s);
    let k = floor(z + s);
    let t = (i + j + k) * G3;
    let x0 = x - (i - t);
    let y0 = y - (j - t);
    let z0 = z - (k - t);
    var o1 = vec3<i32>(0, 1, 0);
    var o2 = vec3<i32>(1, 1, 0);
    if (x0 >= y0) {
        if (y0 >= z0) {
            o1 = vec3<i32>(1, 0, 0); o2 = vec3<i32>(1, 1, 0);
        } else if (x0 >= z0) {
            o1 = vec3<i32>(1, 0, 0); o2 = vec3<i32>(1, 0, 1);
        } else {
            o1 = vec3<i32>(0, 0, 1); o2 = vec3<i32>(1, 0, 1);
        }
    } else if (y0 < z0) {
        o1 = vec3<i32>(0, 0, 1); o2 = vec3<i32>(0, 1, 1);
    } else if (x0 < z0) {
        o1 = vec3<i32>(0, 1, 0); o2 = vec3<i32>(0, 1, 1);
    }
    let ii = i32(i) & 255;
    let jj = i32(j) & 255;
    let kk = i32(k) & 255;
    let h0 = perm(ii + perm(jj + perm(kk)));
    let h1 = perm(ii + o1.x + perm(jj + o1.y + perm(kk + o1.z)));
    let h2 = perm(ii + o2.x + perm(jj + o2.y + perm(kk + o2.z)));
    let h3 = perm(ii + 1 + perm(jj + 1 + perm(kk + 1)));
    let n0 = simplex_corner(h0, x0, y0, z0);
    let n1 = simplex_corner(h1, x0 - f32(o1.x) + G3, y0 - f32(o1.y) + G3, z0 - f32(o1.z) + G3);
    let n2 = simplex_corner(h2, x0 - f32(o2.x) + 2.0 * G3, y0 - f32(o2.y) + 2.0 * G3, z0 - f32(o2.z) + 2.0 * G3);
    let n3 = simplex_corner(h3, x0 - 1.0 + 3.0 * G3, y0 - 1.0 + 3.0 * G3, z0 - 1.0 + 3.0 * G3);
    return 32.0 * (n0 + n1 + n2 + n3);
}

fn of_noise3(p: vec3<f32>) -> f32 {
    return 0.5 + 0.5 * simplex3(p.x, p.y, p.z);
}
