//! Noise: ofNoise simplex values against an independent reference, and the value-noise
//! hashes and tables.

// The reference tables keep the digits the generator printed.
#![allow(clippy::excessive_precision, clippy::approx_constant)]

mod common_pipeline;

use glam::Vec2;
use stormsea::noise::*;

// Reference values from tests/reference/simplex_ref.py, a float64 Python transcription of
// SimplexNoise1234 as shipped in openFrameworks' ofNoise.h (written from the C source, not
// from this crate). Raw noise before the 0.5 + 0.5 n mapping. The Rust is f32, so values
// agree to about 1e-6.
const REF1: [(f32, f32); 10] = [
    (0.0, 0.000000000),
    (0.1, 0.191825980),
    (0.25, 0.379368782),
    (0.4, 0.373131264),
    (1.3, 0.075109424),
    (2.71, 0.182606549),
    (-0.6, 0.047609088),
    (-7.45, -0.149482132),
    (12.5, 0.197753906),
    (300.2, 0.241367040),
];
const REF2: [(f32, f32, f32); 10] = [
    (0.0, 0.0, 0.000000000),
    (0.1, 0.2, 0.478096434),
    (0.5, 0.3, -0.737254724),
    (1.25, -0.75, -0.284973478),
    (-3.3, 2.2, -0.026310018),
    (7.9, 13.1, -0.125102204),
    (-10.0, -10.0, 0.834159222),
    (0.03, 9.99, -0.190777922),
    (-4.9, 0.02, 0.670517245),
    (255.5, 256.5, -0.130630429),
];
const REF3: [(f32, f32, f32, f32); 10] = [
    (0.0, 0.0, 0.0, 0.000000000),
    (0.1, 0.2, 0.3, 0.783717344),
    (0.5, -0.5, 0.25, -0.508880017),
    (1.5, 2.5, -3.5, 0.760099588),
    (-2.2, 7.7, 0.0, -0.797069932),
    (10.1, -0.2, 0.0, -0.256586667),
    (-9.9, 5.5, 0.5, -0.551271189),
    (3.14, 2.72, 1.41, -0.199102267),
    (0.9, 0.9, 0.9, -0.680892480),
    (100.5, -50.25, 0.125, 0.192620232),
];

const TOL: f32 = 2e-5;

#[test]
fn simplex_matches_reference() {
    for (x, want) in REF1 {
        let got = simplex1(x);
        assert!((got - want).abs() < TOL, "noise1({x}) = {got}, want {want}");
        assert!((of_noise1(x) - (0.5 + 0.5 * want)).abs() < TOL);
    }
    for (x, y, want) in REF2 {
        let got = simplex2(x, y);
        assert!(
            (got - want).abs() < TOL,
            "noise2({x},{y}) = {got}, want {want}"
        );
        assert!((of_noise2(x, y) - (0.5 + 0.5 * want)).abs() < TOL);
    }
    for (x, y, z, want) in REF3 {
        let got = simplex3(x, y, z);
        assert!(
            (got - want).abs() < TOL,
            "noise3({x},{y},{z}) = {got}, want {want}"
        );
        assert!((of_noise3(x, y, z) - (0.5 + 0.5 * want)).abs() < TOL);
    }
}

#[test]
fn simplex_lanes_match_scalar() {
    // Eight lanes close together (one simplex cell: corners hashed once) and spread out
    // (hashed per lane) give the scalar function's bits.
    for spacing in [0.0, 0.001, 0.01, 0.07, 0.4, 3.1] {
        for i in 0..300 {
            let (x0, y0, z0) = (
                -40.0 + i as f32 * 0.291,
                17.0 - i as f32 * 0.173,
                0.37 * i as f32,
            );
            let xs: [f32; 8] = std::array::from_fn(|k| x0 + k as f32 * spacing);
            let x = wide::f32x8::new(xs);
            let (y, z) = (wide::f32x8::splat(y0), wide::f32x8::splat(z0));
            let two = simplex2_lanes(x, y).to_array();
            let three = simplex3_lanes(x, y, z).to_array();
            for k in 0..8 {
                assert_eq!(
                    two[k].to_bits(),
                    simplex2(xs[k], y0).to_bits(),
                    "2D at {}",
                    xs[k]
                );
                assert_eq!(
                    three[k].to_bits(),
                    simplex3(xs[k], y0, z0).to_bits(),
                    "3D at {}",
                    xs[k]
                );
            }
        }
    }
}

#[test]
fn simplex_is_zero_on_lattice_points_in_1d() {
    // Both corner gradients are multiplied by a zero distance at integers.
    for i in -5..5 {
        assert_eq!(simplex1(i as f32), 0.0);
        assert_eq!(of_noise1(i as f32), 0.5);
    }
}

#[test]
fn sin_hash_is_the_glsl_formula() {
    // fract(sin(dot(p, (12.9898, 78.233))) * 43758.5453): the dot product in f32 as the shader
    // does it (its rounding moves sin by up to 1e-5 at these arguments, amplified 43758-fold,
    // which is why the sin hash is platform-dependent), then sin and fract in f64. The f32 sin
    // of the crate differs by ~6e-8, amplified to ~0.003: compare within 0.01.
    for (x, y) in [(1, 0), (0, 1), (3, -2), (-7, 5), (40, 13)] {
        let d = (x as f32 * 12.9898f32 + y as f32 * 78.233f32) as f64;
        let want = (d.sin() * 43758.5453).rem_euclid(1.0);
        let got = corner_hash(HashMode::Sin, VERTEX_HASH, x, y) as f64;
        let diff = (got - want).abs();
        assert!(
            diff.min(1.0 - diff) < 0.01,
            "h({x},{y}) = {got}, want {want}"
        );
    }
    assert_eq!(corner_hash(HashMode::Sin, VERTEX_HASH, 0, 0), 0.0);
}

#[test]
fn integer_hash_is_in_range_and_well_spread() {
    let mut sum = 0.0f64;
    let mut n = 0;
    for y in -50..50 {
        for x in -50..50 {
            let h = corner_hash(HashMode::Integer, VERTEX_HASH, x, y);
            assert!((0.0..1.0).contains(&h));
            sum += h as f64;
            n += 1;
        }
    }
    let mean = sum / n as f64;
    assert!((mean - 0.5).abs() < 0.02, "mean {mean}");
    // The two shaders' hashes differ.
    assert_ne!(
        corner_hash(HashMode::Integer, VERTEX_HASH, 3, 4),
        corner_hash(HashMode::Integer, FRAGMENT_HASH, 3, 4)
    );
}

#[test]
fn value_noise_at_lattice_points_is_the_corner_hash() {
    for mode in [HashMode::Sin, HashMode::Integer] {
        for (x, y) in [(0, 0), (5, -3), (-7, 11)] {
            let v = value_noise(mode, VERTEX_HASH, Vec2::new(x as f32, y as f32));
            assert_eq!(v, corner_hash(mode, VERTEX_HASH, x, y));
        }
    }
}

#[test]
fn table_matches_direct() {
    // Tabulated lookups are bit-identical to hashing, inside and outside the table.
    for mode in [HashMode::Sin, HashMode::Integer] {
        let table = Lattice::covering(mode, VERTEX_HASH, Vec2::splat(-3.0), Vec2::splat(6.0));
        for i in 0..2000 {
            let p = Vec2::new(
                -5.0 + (i as f32 * 0.6180339).fract() * 14.0,
                -5.0 + (i as f32 * 0.4142135).fract() * 14.0,
            );
            assert_eq!(
                table.noise(p).to_bits(),
                value_noise(mode, VERTEX_HASH, p).to_bits(),
                "{mode:?} at {p}"
            );
        }
    }
}

#[test]
fn fbm_is_four_octaves() {
    let p = Vec2::new(1.37, -2.71);
    for mode in [HashMode::Sin, HashMode::Integer] {
        let want: f32 = (0..4)
            .map(|k| 0.5f32.powi(k + 1) * value_noise(mode, FRAGMENT_HASH, p * 2f32.powi(k)))
            .sum();
        let got = fbm(mode, FRAGMENT_HASH, p);
        assert!((got - want).abs() < 1e-6);
        assert!((0.0..0.9375).contains(&got));
    }
}

#[test]
fn lattice_columns_match_the_table() {
    // Eight lanes of y at one x give the same bits as eight scalar 2D lookups.
    for mode in [HashMode::Sin, HashMode::Integer] {
        let table = Lattice::covering(mode, VERTEX_HASH, Vec2::splat(-3.0), Vec2::splat(6.0));
        for i in 0..200 {
            let x = -5.0 + i as f32 * 0.0713;
            let ys: [f32; 8] = std::array::from_fn(|k| -5.5 + (i * 8 + k) as f32 * 0.00917);
            let got = table.column_lanes(x, wide::f32x8::new(ys)).to_array();
            for k in 0..8 {
                assert_eq!(
                    got[k].to_bits(),
                    table.noise(Vec2::new(x, ys[k])).to_bits(),
                    "{mode:?} at ({x}, {})",
                    ys[k]
                );
                assert_eq!(table.column_lanes(x, ys[k]).to_bits(), got[k].to_bits());
            }
        }
    }
}

#[test]
fn lattice_column_blends_match_the_table() {
    // The phase noise's shortcut: a column's corners looked up once per lattice row, then
    // blended for eight lanes of y in that row, gives column_lanes' bits; lanes not all in
    // the row are reported so (the caller then takes column_lanes).
    for mode in [HashMode::Sin, HashMode::Integer] {
        let table = Lattice::covering(mode, VERTEX_HASH, Vec2::splat(-3.0), Vec2::splat(6.0));
        let mut in_row = 0;
        for i in 0..300 {
            let x = -4.0 + i as f32 * 0.0531;
            let row = (i % 7) as f32 - 3.0;
            let ys: [f32; 8] = std::array::from_fn(|k| {
                // Mostly inside the row, its edges included; every fifth group leaves it.
                let t = ((i * 8 + k) % 13) as f32 / 12.0;
                if i % 5 == 4 && k == 3 {
                    row + 1.0
                } else {
                    row + t * 0.999_999
                }
            });
            let y = wide::f32x8::new(ys);
            let (all_in, uy) = row_blend(y, row);
            assert_eq!(all_in, i % 5 != 4, "x {x}, row {row}");
            if all_in {
                in_row += 1;
                let got = table.column(x, row).blend(uy).to_array();
                let want = table.column_lanes(x, y).to_array();
                assert_eq!(
                    got.map(f32::to_bits),
                    want.map(f32::to_bits),
                    "x {x}, {ys:?}"
                );
            }
        }
        assert_eq!(in_row, 240);
    }
}

#[test]
fn lattice_row_lanes_match_the_table() {
    // Eight lanes of x: in one cell (spacing 0 and mostly 0.03: the two-column splat), close
    // together (within three cells: the splat-and-select path) and spread out (per-lane
    // loads), near and beyond the table's edges.
    for mode in [HashMode::Sin, HashMode::Integer] {
        let table = Lattice::covering(mode, VERTEX_HASH, Vec2::splat(-3.0), Vec2::splat(6.0));
        let mut row = LatticeRow::default();
        for j in 0..20 {
            let y = -4.0 + j as f32 * 0.53;
            table.row(y, &mut row);
            for spacing in [0.0, 0.03, 0.2, 0.29, 0.41, 1.7] {
                for i in 0..120 {
                    let x0 = -7.0 + i as f32 * 0.13;
                    let xs: [f32; 8] = std::array::from_fn(|k| x0 + k as f32 * spacing);
                    let got = row.noise_lanes(&table, wide::f32x8::new(xs)).to_array();
                    for k in 0..8 {
                        assert_eq!(
                            got[k].to_bits(),
                            table.noise(Vec2::new(xs[k], y)).to_bits(),
                            "{mode:?} at ({}, {y}), spacing {spacing}",
                            xs[k]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn lattice_rows_match_the_table() {
    // A row prepared for y gives the same bits as the 2D lookup, inside and outside the table.
    for mode in [HashMode::Sin, HashMode::Integer] {
        let table = Lattice::covering(mode, VERTEX_HASH, Vec2::splat(-3.0), Vec2::splat(6.0));
        let mut row = LatticeRow::default();
        for j in 0..40 {
            let y = -5.0 + j as f32 * 0.37;
            table.row(y, &mut row);
            for i in 0..300 {
                let x = -6.0 + i as f32 * 0.0517;
                assert_eq!(
                    row.noise(&table, x).to_bits(),
                    table.noise(Vec2::new(x, y)).to_bits(),
                    "{mode:?} at ({x}, {y})"
                );
            }
        }
    }
}

#[test]
fn fbm_over_a_run_equals_fbm_point_by_point() {
    // Runs as neighbouring fragments give them: small steps (cells shared by consecutive
    // points at the coarse octaves), large jumps, negative coordinates, repeats and the
    // fragment hash's large arguments; every value bit for bit as `fbm` of that point.
    let mut next = common_pipeline::uniform(0x9e37_79b9_7f4a_7c15);
    let (mut shared, mut total) = (0, 0);
    for mode in [HashMode::Sin, HashMode::Integer] {
        for run in 0..2000 {
            let len = 1 + run % 16;
            let mut p = Vec2::new(next() * 3000.0, next() * 3000.0);
            let step = [0.01, 0.2, 3.0][run % 3];
            let points: Vec<Vec2> = (0..len)
                .map(|_| {
                    if next() > 0.8 {
                        p = Vec2::new(next() * 3000.0, next() * 3000.0);
                    } else {
                        p += Vec2::new(next(), next()) * step;
                    }
                    p
                })
                .collect();
            let mut out = vec![f32::NAN; len];
            fbm_run(mode, FRAGMENT_HASH, &points, &mut out);
            for (k, (&q, &v)) in points.iter().zip(&out).enumerate() {
                let want = fbm(mode, FRAGMENT_HASH, q);
                assert_eq!(v.to_bits(), want.to_bits(), "{mode:?} point {k} {q}");
                if k > 0 && points[k - 1].floor() == q.floor() {
                    shared += 1;
                }
                total += 1;
            }
        }
    }
    // The runs did exercise the shared path.
    assert!(shared > total / 10, "{shared} of {total}");
}
