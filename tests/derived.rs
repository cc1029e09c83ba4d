//! Varyings derived from the position ([`Derived`]) against the same varyings stored per
//! vertex: every pixel's fragment gets the same values and derivatives, up to rounding.

mod common_pipeline;

use common_pipeline::uniform;
use glam::{Vec3, Vec4};
use std::sync::Mutex;
use stormsea::pipeline::vertex::{viewport_transform, Derived, MAX_VARYINGS};
use stormsea::pipeline::{
    self, Counters, Draw, Fragment, FragmentShader, Probe, StageTimes, VertexBuffer,
};

impl FragmentShader for Record {
    fn shade(&self, f: &Fragment) -> Vec3 {
        let pad = |v: &[f32]| {
            let mut o = [0.0; MAX_VARYINGS];
            o[..v.len()].copy_from_slice(v);
            o
        };
        self.0
            .lock()
            .unwrap()
            .push(((f.x, f.y), pad(f.var), pad(f.ddx), pad(f.ddy)));
        Vec3::ZERO
    }
}

const W: u32 = 48;
const H: u32 = 32;

/// One fragment: pixel, varyings, `ddx`, `ddy`.
type Recorded = (
    (u32, u32),
    [f32; MAX_VARYINGS],
    [f32; MAX_VARYINGS],
    [f32; MAX_VARYINGS],
);

/// Records each fragment by pixel.
struct Record(Mutex<Vec<Recorded>>);

/// Draws `vb`'s triangles: the fragments sorted by pixel, and the counters.
fn fragments(vb: &VertexBuffer, tris: &[[u32; 3]]) -> (Vec<Recorded>, Counters) {
    let rec = Record(Mutex::new(Vec::new()));
    let draws = [Draw {
        vertices: vb,
        indices: &tris.to_vec(),
        shader: &rec,
        blend: pipeline::Blend::Opaque,
        cull: pipeline::Cull::None,
    }];
    let target = pipeline::Target {
        width: W,
        height: H,
        samples: 1,
        derivative_scale: 1.0,
    };
    let mut counters = Counters::default();
    pipeline::draw_frame_probed(
        &draws,
        &|_, _| Vec3::ZERO,
        target,
        &mut counters,
        &mut StageTimes::default(),
        &Probe::off(),
    );
    let mut out = rec.0.into_inner().unwrap();
    out.sort_by_key(|f| f.0);
    (out, counters)
}

#[test]
fn derived_varyings_shade_as_stored_ones() {
    let mut rnd = uniform(11);
    // Two derived varyings of clip x, y and w, after one stored.
    let rows = [
        (Vec4::new(2.0 * rnd(), 3.0 * rnd(), 0.0, 5.0 * rnd()), rnd()),
        (Vec4::new(rnd(), -4.0 * rnd(), 0.0, 2.0), 3.0 * rnd()),
    ];
    let derived = Derived::new(&rows);
    let mut clip = Vec::new();
    let mut tris = Vec::new();
    for t in 0..60u32 {
        // Perspective: w from 0.3 to 4; one corner of every fifth triangle in front of the
        // near plane, so that clipping cuts pieces with corners of their own.
        for c in 0..3 {
            let w = 2.15 + 1.85 * rnd();
            let z = if t % 5 == 0 && c == 0 {
                -1.5 * w
            } else {
                0.9 * w * rnd()
            };
            clip.push(Vec4::new(1.3 * w * rnd(), 1.3 * w * rnd(), z, w));
        }
        tris.push([3 * t, 3 * t + 1, 3 * t + 2]);
    }
    let stored_only: Vec<f32> = clip
        .iter()
        .enumerate()
        .flat_map(|(i, &p)| {
            let d = derived.at_clip(p).to_array();
            [i as f32 * 0.01, d[0], d[1]]
        })
        .collect();
    let mut a = VertexBuffer {
        pos: clip.clone(),
        varyings: stored_only,
        stride: 3,
        ..Default::default()
    };
    viewport_transform(&mut a, W, H);
    let mut b = VertexBuffer {
        pos: clip.clone(),
        varyings: (0..clip.len()).map(|i| i as f32 * 0.01).collect(),
        stride: 1,
        ..Default::default()
    }
    .with_derived(derived);
    viewport_transform(&mut b, W, H);
    assert_eq!(b.varying_count(), 3);
    let ((fa, ca), (fb, _)) = (fragments(&a, &tris), fragments(&b, &tris));
    assert!(fa.len() > 300, "{} fragments", fa.len());
    assert!(ca.triangles_clipped > 0, "nothing clipped");
    assert_eq!(fa.len(), fb.len());
    // Setup snaps corners to 1/256 pixel and interpolates stored varyings over the snapped
    // triangle, while derived ones are evaluated at the pixel itself: they may differ by what
    // a varying changes over half a snapping step (1/512 pixel), plus rounding. Allowed: twice
    // that, for values and (a difference of two of them) derivatives alike.
    let mut worst = 0f32;
    for (x, y) in fa.iter().zip(&fb) {
        assert_eq!(x.0, y.0);
        // The stored varying: the same interpolation, bit for bit.
        assert_eq!(x.1[0].to_bits(), y.1[0].to_bits(), "at {:?}", x.0);
        for k in 1..3 {
            let tol = (x.2[k].abs() + x.3[k].abs()) / 256.0 + 2e-5 * (1.0 + x.1[k].abs());
            for (a, b) in [(x.1[k], y.1[k]), (x.2[k], y.2[k]), (x.3[k], y.3[k])] {
                worst = worst.max((a - b).abs() / tol);
            }
        }
        assert!(x.1[3..].iter().chain(&y.1[3..]).all(|&v| v == 0.0));
    }
    assert!(worst <= 1.0, "errors up to {worst} times the allowance");
}
