//! Cloud layout (ofApp::setup and build_Cloud) and the UV spheres that make each cloud.
//!
//! Placement draws from [`Rng`] in a fixed order, so a seed gives the same sky everywhere.
//! Each sphere is a correct, watertight UV sphere (the shipped code's wrong index offsets are
//! not reproduced). All spheres share one topology, so indices are implicit:
//! sphere `s`, local triangle `k` uses `topology[k] + s * vertices_per_sphere`.

use super::camera::Camera;
use super::rng::Rng;
use crate::scene::Clouds;
use glam::Vec3;
use rayon::prelude::*;

/// One sphere of a cloud, in world space (cloud scale already applied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
}

/// One cloud: its centre and the spheres that make it.
#[derive(Clone, Debug, PartialEq)]
pub struct Cloud {
    pub center: Vec3,
    pub scale: f32,
    pub spheres: Vec<Sphere>,
}

/// Places `count` clouds as SCENE.md describes.
pub fn layout(c: &Clouds) -> Vec<Cloud> {
    let mut rng = Rng::new(c.seed);
    (0..c.count)
        .map(|_| {
            let center = Vec3::new(
                rng.range(c.center_x),
                rng.range(c.center_y),
                rng.range(c.center_z),
            );
            let scale = rng.range(c.scale);
            let mut spheres = vec![Sphere {
                center,
                radius: rng.range(c.core_radius) * scale,
            }];
            let extra = rng.range(c.spheres) as u32;
            for _ in 0..extra {
                let angle = rng.uniform(0.0, std::f32::consts::TAU);
                let dist = rng.range(c.distance);
                let height = rng.range(c.height);
                let radius = rng.range(c.radius);
                let offset = Vec3::new(angle.cos() * dist, height, angle.sin() * dist);
                spheres.push(Sphere {
                    center: center + offset * scale,
                    radius: radius * scale,
                });
            }
            Cloud {
                center,
                scale,
                spheres,
            }
        })
        .collect()
}

/// A unit UV sphere: `rings` latitude bands and `segments` longitude segments, poles shared.
#[derive(Clone, Debug, PartialEq)]
pub struct UvSphere {
    /// Unit positions, which are also the normals.
    pub points: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl UvSphere {
    pub fn new(rings: u32, segments: u32) -> Self {
        let mut points = vec![Vec3::Y];
        for r in 1..rings {
            let phi = std::f32::consts::PI * r as f32 / rings as f32;
            let (sp, cp) = phi.sin_cos();
            for s in 0..segments {
                let theta = std::f32::consts::TAU * s as f32 / segments as f32;
                let (st, ct) = theta.sin_cos();
                points.push(Vec3::new(sp * ct, cp, sp * st));
            }
        }
        let south = points.len() as u32;
        points.push(Vec3::NEG_Y);
        let ring = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
        let mut triangles = Vec::new();
        for s in 0..segments {
            triangles.push([0, ring(1, s + 1), ring(1, s)]);
        }
        for r in 1..rings - 1 {
            for s in 0..segments {
                let (a, b) = (ring(r, s), ring(r, s + 1));
                let (c, d) = (ring(r + 1, s), ring(r + 1, s + 1));
                triangles.push([a, b, d]);
                triangles.push([a, d, c]);
            }
        }
        for s in 0..segments {
            triangles.push([south, ring(rings - 1, s), ring(rings - 1, s + 1)]);
        }
        UvSphere { points, triangles }
    }

    /// Radius of a ball about the centre that no triangle reaches: the least distance from
    /// the centre to a triangle's plane (a triangle is no nearer than its plane), so the
    /// ball lies inside the closed surface.
    pub fn inner_radius(&self) -> f32 {
        let p = |k: u32| self.points[k as usize].as_dvec3();
        let least = self.triangles.iter().fold(f64::INFINITY, |m, t| {
            let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
            let n = (b - a).cross(c - a);
            match n.length() {
                0.0 => m,
                l => m.min(n.dot(a).abs() / l),
            }
        });
        // Rounded down, so the f32 radius is no larger than the bound.
        (least * (1.0 - 1e-6)) as f32
    }
}

/// The cloud spheres a frame draws, in layout order, with the shared sphere topology.
#[derive(Clone, Debug)]
pub struct CloudMesh {
    pub spheres: Vec<Sphere>,
    pub unit: UvSphere,
    /// Spheres dropped because they lie wholly outside the view (their triangles could not
    /// cover a sample, so dropping them changes nothing but the work).
    pub culled: usize,
    /// The triangles a draw of the mesh needs, where some are left out
    /// ([`CloudMesh::unenclosed_faces`]); `None`: all of them. The triangles keep their
    /// numbers (the draw's live runs skip the others), the vertices are only those the kept
    /// triangles use, numbered in mesh order. A view of the whole mesh (the wireframe, the
    /// GPU backend) needs `None`.
    pub faces: Option<CloudFaces>,
}

impl CloudMesh {
    /// Every sphere of the layout.
    pub fn build(c: &Clouds) -> Self {
        Self::build_visible(c, |_| true)
    }

    /// The spheres `visible` accepts, in layout order.
    pub fn build_visible(c: &Clouds, visible: impl Fn(&Sphere) -> bool) -> Self {
        Self::from_clouds(c, layout(c), visible)
    }

    /// [`CloudMesh::build_visible`] sorted back to front from `eye`, for blending: clouds by
    /// the distance of their centres, the spheres of each cloud by theirs, farthest first
    /// (ties keep layout order, so the order is the same on every run).
    pub fn build_sorted(c: &Clouds, eye: Vec3, visible: impl Fn(&Sphere) -> bool) -> Self {
        let mut clouds = layout(c);
        let far_first =
            |a: Vec3, b: Vec3| b.distance_squared(eye).total_cmp(&a.distance_squared(eye));
        clouds.sort_by(|a, b| far_first(a.center, b.center));
        for cl in &mut clouds {
            cl.spheres.sort_by(|a, b| far_first(a.center, b.center));
        }
        Self::from_clouds(c, clouds, visible)
    }

    fn from_clouds(c: &Clouds, clouds: Vec<Cloud>, visible: impl Fn(&Sphere) -> bool) -> Self {
        let all: Vec<Sphere> = clouds.into_iter().flat_map(|c| c.spheres).collect();
        let total = all.len();
        let spheres: Vec<Sphere> = all.into_iter().filter(|s| visible(s)).collect();
        CloudMesh {
            culled: total - spheres.len(),
            spheres,
            unit: UvSphere::new(c.rings, c.segments),
            faces: None,
        }
    }

    /// Triangles of the whole layout, culled spheres included.
    pub fn scene_triangle_count(&self) -> usize {
        (self.spheres.len() + self.culled) * self.unit.triangles.len()
    }

    /// Vertices of the whole layout, culled spheres included.
    pub fn scene_vertex_count(&self) -> usize {
        (self.spheres.len() + self.culled) * self.unit.points.len()
    }

    /// Vertices the mesh's draw has: all of them, or with [`CloudMesh::faces`] those that
    /// kept triangles use.
    pub fn vertex_count(&self) -> usize {
        match &self.faces {
            Some(f) => f.used_count(),
            None => self.spheres.len() * self.unit.points.len(),
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.spheres.len() * self.unit.triangles.len()
    }

    /// World position and normal of vertex `i` (of [`CloudMesh::vertex_count`]).
    #[inline]
    pub fn vertex(&self, i: usize) -> (Vec3, Vec3) {
        let m = self.faces.as_ref().map_or(i, |f| f.mesh_vertex(i));
        let per = self.unit.points.len();
        let s = &self.spheres[m / per];
        let n = self.unit.points[m % per];
        (s.center + n * s.radius, n)
    }

    /// Vertices of each sphere, in the numbering of [`CloudMesh::vertex`].
    pub fn sphere_vertex_counts(&self) -> Vec<usize> {
        let per = self.unit.points.len();
        (0..self.spheres.len())
            .map(|s| match &self.faces {
                Some(f) => f.used_before((s + 1) * per) - f.used_before(s * per),
                None => per,
            })
            .collect()
    }

    /// Sphere `s`'s vertices in the numbering of [`CloudMesh::vertex`] (they follow the
    /// previous spheres'), in order: world position and normal.
    pub fn sphere_vertices(&self, s: usize) -> impl Iterator<Item = (Vec3, Vec3)> + '_ {
        let per = self.unit.points.len();
        let points: Box<dyn Iterator<Item = usize>> = match &self.faces {
            Some(f) => Box::new(f.used_in(s * per..(s + 1) * per).map(move |m| m - s * per)),
            None => Box::new(0..per),
        };
        let sphere = &self.spheres[s];
        points.map(move |k| {
            let n = self.unit.points[k];
            (sphere.center + n * sphere.radius, n)
        })
    }

    /// Triangle `t`'s vertices. With [`CloudMesh::faces`], a left-out triangle's corners that
    /// no kept triangle uses are `u32::MAX` (no vertex): only kept ones are drawn.
    #[inline]
    pub fn triangle(&self, t: usize) -> [u32; 3] {
        let per_t = self.unit.triangles.len();
        self.counting(|| self.sphere_triangle(t / per_t, t % per_t))
    }

    /// Triangles `start..start + out.len()` into `out` ([`CloudMesh::triangle`], stepping
    /// through the spheres instead of dividing for each). With faces, each corner's number
    /// counts bits: where the CPU has POPCNT that is one instruction.
    pub fn fill_triangles(&self, start: usize, out: &mut [[u32; 3]]) {
        self.counting(|| self.fill_in_order(start, out))
    }

    #[inline(always)]
    fn fill_in_order(&self, start: usize, out: &mut [[u32; 3]]) {
        let per_t = self.unit.triangles.len();
        let (mut s, mut k) = (start / per_t, start % per_t);
        for o in out {
            *o = self.sphere_triangle(s, k);
            k += 1;
            if k == per_t {
                (s, k) = (s + 1, 0);
            }
        }
    }

    /// Runs `f` built with POPCNT where the faces found the CPU has it (`f` must only call
    /// `#[inline(always)]` code for that to reach it).
    #[inline(always)]
    fn counting<R>(&self, f: impl FnOnce() -> R) -> R {
        #[cfg(target_arch = "x86_64")]
        if self.faces.as_ref().is_some_and(|faces| faces.popcnt) {
            // SAFETY: the CPU has POPCNT (`CloudFaces::popcnt`).
            return unsafe { crate::lane::with_popcnt(f) };
        }
        f()
    }

    /// Triangle `k` of sphere `s`.
    #[inline(always)]
    fn sphere_triangle(&self, s: usize, k: usize) -> [u32; 3] {
        let base = s * self.unit.points.len();
        let [a, b, c] = self.unit.triangles[k];
        match &self.faces {
            // Written out: `map` over the array was a call of its own per triangle.
            Some(f) => {
                let n = |v: u32| f.number_or_max(base + v as usize);
                [n(a), n(b), n(c)]
            }
            None => [a, b, c].map(|v| base as u32 + v),
        }
    }

    /// The triangles an opaque draw from `camera` needs: all but those lying wholly inside
    /// another sphere of the mesh, deeper than [`Camera::depth_separation`], which the
    /// other sphere's front faces hide at every sample.
    ///
    /// Why that holds: sphere `B` qualifies only if its ball lies wholly beyond the near
    /// plane, so the eye is outside it and none of its triangles is clipped there. A ray
    /// from the eye through a sample to a point `p` of a triangle inside `B` enters `B`'s
    /// closed surface before `p`, through a front face that covers the sample (setup and
    /// the fill rule are watertight); `p` lies at least the separation inside that surface,
    /// so its depth loses the test however both are rounded. The nearest surface along
    /// every ray is never such a triangle, so every sample keeps the same winner and the
    /// image is unchanged. Blended draws need every layer, so they keep the whole mesh.
    pub fn unenclosed_faces(&self, camera: &Camera) -> CloudFaces {
        let unit = &self.unit;
        let inner = unit.inner_radius();
        // How far a vertex of sphere `s` (centre + unit * radius, in f32) may lie from where
        // exact arithmetic puts it.
        let rounding = |s: &Sphere| 4.0 * f32::EPSILON * (s.center.abs().max_element() + s.radius);
        // The balls that hide what lies in them: the inner ball of each sphere wholly
        // beyond the near plane, less the depth separation at its far side and the rounding
        // of its vertices; by centre x, for a sweep.
        let mut balls: Vec<(Vec3, f32)> = self
            .spheres
            .iter()
            .filter_map(|s| {
                let depth = camera.view_depth(s.center);
                if depth - s.radius <= camera.near {
                    return None;
                }
                let r = s.radius * inner - camera.depth_separation(depth + s.radius) - rounding(s);
                (r > 0.0).then_some((s.center, r))
            })
            .collect();
        balls.sort_by(|a, b| a.0.x.total_cmp(&b.0.x));
        let widest = balls.iter().fold(0.0f32, |m, b| m.max(b.1));
        let per_t = unit.triangles.len();
        // Every triangle kept: a bit per triangle, none past the last.
        let full = ones(per_t);
        let north_to_south = unit.points.windows(2).all(|w| w[0].y >= w[1].y);
        // The unit points by coordinate, for the vertex tests' lanes.
        let coord = |f: fn(&Vec3) -> f32| unit.points.iter().map(f).collect::<Vec<f32>>();
        let (xs, ys, zs) = (coord(|p| p.x), coord(|p| p.y), coord(|p| p.z));
        // Per sphere, a bit per triangle it keeps.
        let by_sphere: Vec<Vec<u64>> = self
            .spheres
            .par_iter()
            .map(|s| {
                let reach = s.radius + widest;
                let lo = balls.partition_point(|b| b.0.x < s.center.x - reach);
                let hi = balls.partition_point(|b| b.0.x <= s.center.x + reach);
                // Vertex u (unit) lies in ball (c, r) when |s.center + radius u - c| < r:
                // u . d > (radius^2 + |d|^2 - r^2) / (2 radius) with d = c - s.center (|u| is
                // 1 to within rounding, allowed for with the dot's own rounding).
                let mut near: Vec<(Vec3, f32)> = Vec::new();
                for &(c, r) in &balls[lo..hi] {
                    let r = r - rounding(s);
                    let d = c - s.center;
                    let dist = d.length();
                    if r <= 0.0 || dist >= r + s.radius || c == s.center && r <= s.radius {
                        continue;
                    }
                    if dist + s.radius * (1.0 + 1e-6) < r {
                        return vec![0; full.len()];
                    }
                    let (rad, dd, rr) = (s.radius as f64, dist as f64, r as f64);
                    let t = (rad * rad * (1.0 + 1e-6) + dd * dd - rr * rr) / (2.0 * rad);
                    // Widened by the f32 rounding of t and of the dot below.
                    let t = t as f32;
                    near.push((
                        d,
                        t + 4.0 * f32::EPSILON * t.abs() + 8.0 * f32::EPSILON * dist,
                    ));
                    if near.len() == 64 {
                        break;
                    }
                }
                let mut words_out = full.clone();
                if near.is_empty() {
                    return words_out;
                }
                let mut inside = vec![0u64; unit.points.len()];
                for (j, &(d, t)) in near.iter().enumerate() {
                    // Only vertices in the cap's band of latitudes (unit y within the cap's
                    // polar angle range, widened a little) can pass: where the points run
                    // from north to south (as UvSphere::new makes them), only that band is
                    // tested.
                    let dist = d.length();
                    let (axis, cap) = (d.y / dist, (t / dist).clamp(-1.0, 1.0));
                    let (pa, half) = (axis.clamp(-1.0, 1.0).acos(), cap.acos());
                    let top = (pa - half - 1e-3).max(0.0).cos();
                    let bottom = (pa + half + 1e-3).min(std::f32::consts::PI).cos();
                    let (lo, hi) = match north_to_south {
                        true => (
                            unit.points.partition_point(|p| p.y > top),
                            unit.points.partition_point(|p| p.y >= bottom),
                        ),
                        false => (0, unit.points.len()),
                    };
                    let bit = 1u64 << j;
                    let points = xs[lo..hi].iter().zip(&ys[lo..hi]).zip(&zs[lo..hi]);
                    for (m, ((x, y), z)) in inside[lo..hi].iter_mut().zip(points) {
                        *m |= if x * d.x + y * d.y + z * d.z > t {
                            bit
                        } else {
                            0
                        };
                    }
                }
                for (word, tris) in words_out.iter_mut().zip(unit.triangles.chunks(64)) {
                    for (k, t) in tris.iter().enumerate() {
                        let shared = t.iter().fold(!0u64, |m, &v| m & inside[v as usize]);
                        *word &= !(((shared != 0) as u64) << k);
                    }
                }
                words_out
            })
            .collect();
        // One bit per mesh triangle, set where it is kept, and one per mesh vertex, set where
        // a kept triangle uses it: each sphere's words placed at its first triangle's and
        // vertex's bit.
        let kept = place_bits(by_sphere.iter().map(|w| &w[..]), per_t);
        let per_v = unit.points.len();
        let every = ones(per_v);
        let used: Vec<Vec<u64>> = by_sphere
            .par_iter()
            .map(|words| {
                // Most spheres keep all their triangles or none.
                if *words == full {
                    return every.clone();
                }
                let mut used = vec![0u64; every.len()];
                for (i, &word) in words.iter().enumerate() {
                    let mut w = word;
                    while w != 0 {
                        let t = i * 64 + w.trailing_zeros() as usize;
                        w &= w - 1;
                        for &v in &unit.triangles[t] {
                            used[v as usize / 64] |= 1 << (v % 64);
                        }
                    }
                }
                used
            })
            .collect();
        let used = place_bits(used.iter().map(|w| &w[..]), per_v);
        let mut before = Vec::with_capacity(used.len());
        let mut acc = 0u32;
        for w in &used {
            before.push(acc);
            acc += w.count_ones();
        }
        let count: usize = kept.iter().map(|w| w.count_ones() as usize).sum();
        CloudFaces {
            enclosed: self.triangle_count() - count,
            kept,
            used,
            before,
            used_count: acc as usize,
            popcnt: crate::lane::has_popcnt(),
        }
    }
}

/// A set of `bits` bits, all set (and no spare bit of its last word).
fn ones(bits: usize) -> Vec<u64> {
    (0..bits.div_ceil(64))
        .map(|i| match bits - i * 64 {
            k if k >= 64 => !0,
            k => (1u64 << k) - 1,
        })
        .collect()
}

/// Bit sets of `per` bits each (in words, the last one's spare bits clear), one after
/// another in one set.
fn place_bits<'a>(sets: impl ExactSizeIterator<Item = &'a [u64]>, per: usize) -> Vec<u64> {
    let mut out = vec![0u64; (sets.len() * per).div_ceil(64)];
    for (a, w) in sets.enumerate() {
        for (i, &word) in w.iter().enumerate() {
            let at = a * per + i * 64;
            let (k, shift) = (at / 64, at % 64);
            out[k] |= word << shift;
            if shift != 0 && k + 1 < out.len() {
                out[k + 1] |= word >> (64 - shift);
            }
        }
    }
    out
}

/// Which of a [`CloudMesh`]'s triangles its opaque draw needs, a bit per mesh triangle; the
/// mesh's [`Indices::live_runs`](crate::pipeline::Indices::live_runs) are then the runs of
/// kept triangles, so the rasterizer counts the rest culled without fetching them. The
/// vertices no kept triangle uses are left out too: a mesh with faces numbers only the used
/// ones ([`CloudMesh::vertex`]), in mesh order.
#[derive(Clone, Debug, Default)]
pub struct CloudFaces {
    /// A bit per mesh triangle, set where it is kept.
    kept: Vec<u64>,
    /// A bit per mesh vertex (each sphere's unit points in turn), set where a kept triangle
    /// uses it.
    used: Vec<u64>,
    /// Per word of `used`, the set bits of the words before it: a used vertex's number.
    before: Vec<u32>,
    /// Vertices used.
    used_count: usize,
    /// Whether the CPU has POPCNT, which the vertex numbers count bits with
    /// ([`has_popcnt`](crate::lane::has_popcnt) when the faces were made).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    popcnt: bool,
    /// Mesh triangles left out as hidden inside another sphere.
    pub enclosed: usize,
}

impl CloudFaces {
    /// Whether mesh triangle `t` is kept.
    pub fn keeps(&self, t: usize) -> bool {
        self.kept[t / 64] >> (t % 64) & 1 != 0
    }

    /// Vertices the kept triangles use.
    pub fn used_count(&self) -> usize {
        self.used_count
    }

    /// The number of mesh vertex `m` among the used ones, if a kept triangle uses it.
    #[inline]
    pub fn vertex_number(&self, m: usize) -> Option<u32> {
        Some(self.number_or_max(m)).filter(|&n| n != u32::MAX)
    }

    /// [`CloudFaces::vertex_number`], `u32::MAX` for an unused vertex (without a branch:
    /// the draw's index fetches take it).
    #[inline(always)]
    fn number_or_max(&self, m: usize) -> u32 {
        let (w, bit) = (m / 64, m % 64);
        let word = self.used[w];
        let n = self.before[w] + (word & ((1u64 << bit) - 1)).count_ones();
        if word >> bit & 1 != 0 {
            n
        } else {
            u32::MAX
        }
    }

    /// Used vertices among mesh vertices `0..m`.
    #[inline]
    fn used_before(&self, m: usize) -> usize {
        match self.used.get(m / 64) {
            Some(&word) => {
                let below = word & ((1u64 << (m % 64)) - 1);
                (self.before[m / 64] + below.count_ones()) as usize
            }
            None => self.used_count,
        }
    }

    /// The used mesh vertices in `range`, in order.
    fn used_in(&self, range: std::ops::Range<usize>) -> impl Iterator<Item = usize> + '_ {
        let words = range.start / 64..range.end.div_ceil(64);
        words.flat_map(move |w| {
            let (lo, hi) = (w * 64, w * 64 + 64);
            let mut word = self.used[w];
            if range.start > lo {
                word &= !0u64 << (range.start - lo);
            }
            if range.end < hi {
                word &= (1u64 << (range.end - lo)) - 1;
            }
            std::iter::from_fn(move || {
                (word != 0).then(|| {
                    let b = word.trailing_zeros() as usize;
                    word &= word - 1;
                    lo + b
                })
            })
        })
    }

    /// The mesh vertex that is used vertex `i` (below [`CloudFaces::used_count`]); for
    /// random access (the vertex stage walks [`CloudMesh::sphere_vertices`]).
    #[inline]
    pub fn mesh_vertex(&self, i: usize) -> usize {
        let w = self.before.partition_point(|&b| b as usize <= i) - 1;
        let mut word = self.used[w];
        for _ in 0..i - self.before[w] as usize {
            word &= word - 1;
        }
        w * 64 + word.trailing_zeros() as usize
    }

    /// The first triangle from `t` (up to `end`) whose bit is `set`.
    fn next(&self, mut t: usize, end: usize, set: bool) -> usize {
        while t < end {
            let word = self.kept[t / 64] ^ if set { 0 } else { !0 };
            let bits = word >> (t % 64);
            if bits != 0 {
                return (t + bits.trailing_zeros() as usize).min(end);
            }
            t = (t / 64 + 1) * 64;
        }
        end
    }

    /// The runs of kept triangles within `start..end`, in order.
    pub fn kept_runs(&self, start: usize, end: usize, each: &mut dyn FnMut(usize, usize)) {
        let mut t = self.next(start, end, true);
        while t < end {
            let stop = self.next(t, end, false);
            each(t, stop);
            t = self.next(stop, end, true);
        }
    }
}
