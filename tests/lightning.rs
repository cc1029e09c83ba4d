//! Lightning: off changes nothing; on, a seeded bolt, a glowing cloud and lit waves.

use stormsea::geometry::lightning::bolt;
use stormsea::shaders::lightning::Flash;
use stormsea::{render, Preset, Scene, View};

fn storm(extra: &[&str]) -> Scene {
    let mut sets: Vec<String> = vec![
        "frame.width=320".into(),
        "frame.height=180".into(),
        "ocean.n=256".into(),
    ];
    sets.extend(extra.iter().map(|s| s.to_string()));
    Scene::preset_with_overrides(Preset::Storm, &sets).unwrap()
}

fn luminance(img: &stormsea::Image, x0: u32, y0: u32, x1: u32, y1: u32) -> u64 {
    let mut sum = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            sum += img.pixel(x, y).iter().map(|&v| v as u64).sum::<u64>();
        }
    }
    sum
}

#[test]
fn lightning_off_leaves_the_image_byte_identical() {
    let plain = render(&storm(&[]), View::Shaded).unwrap().image;
    // Every other lightning setting changed, but off: nothing of it may show.
    let off = storm(&[
        "lightning.intensity=50",
        "lightning.seed=99",
        "lightning.width=30",
        "lightning.cloud_radius=900",
    ]);
    assert!(!off.lightning.enabled);
    assert_eq!(plain.data, render(&off, View::Shaded).unwrap().image.data);
}

#[test]
fn lightning_on_draws_a_bolt_and_lights_cloud_and_waves() {
    let plain = render(&storm(&[]), View::Shaded).unwrap().image;
    let lit = render(&storm(&["lightning.enabled=true"]), View::Shaded).unwrap();
    let img = &lit.image;
    // The bolt: some pixels near white where the plain frame has none.
    let bright = |i: &stormsea::Image| {
        i.data
            .chunks(3)
            .filter(|p| p.iter().all(|&v| v > 220))
            .count()
    };
    assert!(
        bright(img) > bright(&plain) + 20,
        "{} vs {}",
        bright(img),
        bright(&plain)
    );
    // The cloud around the bolt's start (upper left of centre) and the sea below its end
    // (lower left of centre) are brighter; the far right of the sky is untouched.
    let (w, h) = (img.width, img.height);
    assert!(
        luminance(img, w / 5, 0, w / 2, h / 4)
            > luminance(&plain, w / 5, 0, w / 2, h / 4) * 11 / 10
    );
    assert!(
        luminance(img, w / 4, h * 6 / 10, w / 2, h * 8 / 10)
            > luminance(&plain, w / 4, h * 6 / 10, w / 2, h * 8 / 10)
    );
    assert_eq!(
        luminance(img, w - 10, 0, w, 10),
        luminance(&plain, w - 10, 0, w, 10)
    );
}

#[test]
fn bolt_is_seeded_connected_and_finite() {
    let mut l = Preset::Storm.scene().lightning;
    l.enabled = true;
    let a = bolt(&l);
    assert_eq!(a, bolt(&l), "same seed, same bolt");
    // The main channel (128 segments) runs from start to end without gaps.
    assert_eq!(a[0].a, glam::Vec3::from(l.start));
    assert_eq!(a[127].b, glam::Vec3::from(l.end));
    for w in a[..128].windows(2) {
        assert_eq!(w[0].b, w[1].a);
    }
    assert!(a.len() > 128, "branches");
    assert!(a.iter().all(|s| s.a.is_finite() && s.b.is_finite()));
    l.seed += 1;
    assert_ne!(a, bolt(&l));
}

#[test]
fn flash_brightness_follows_its_time() {
    let view = glam::Mat4::IDENTITY;
    let mut s = storm(&[
        "lightning.enabled=true",
        "lightning.at=2.0",
        "lightning.duration=0.5",
    ]);
    s.time = 2.0;
    let peak = Flash::new(&s, view).unwrap().color;
    let c = glam::Vec3::from(s.lightning.color) * s.lightning.intensity;
    assert!((peak - c).abs().max_element() < 1e-6);
    s.time = 2.5;
    let later = Flash::new(&s, view).unwrap().color;
    assert!((later - c * (-1.0f32).exp()).abs().max_element() < 1e-6);
    s.lightning.enabled = false;
    assert!(Flash::new(&s, view).is_none());
}
