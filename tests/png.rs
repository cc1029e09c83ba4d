//! The parallel PNG encoder writes exactly what the `image` crate's encoder writes with fast
//! compression and the Paeth filter (which stormsea used before, on one thread), for any
//! image and any thread count, and the file decodes back to the image.

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};
use stormsea::geometry::Rng;
use stormsea::output::encode_png;
use stormsea::{render, with_threads, Image, Preset, Scene, View};

fn reference(img: &Image) -> Vec<u8> {
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Paeth)
        .write_image(&img.data, img.width, img.height, ExtendedColorType::Rgb8)
        .unwrap();
    out
}

fn image(width: u32, height: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> Image {
    let mut data = Vec::with_capacity((width * height * 3) as usize);
    for y in 0..height {
        for x in 0..width {
            data.extend_from_slice(&f(x, y));
        }
    }
    Image {
        width,
        height,
        data,
    }
}

fn check(name: &str, img: &Image) {
    let want = reference(img);
    for threads in [1, 2, 3] {
        let got = with_threads(Some(threads), || encode_png(img))
            .unwrap()
            .unwrap();
        assert!(got == want, "{name}, {threads} threads: PNG bytes differ");
    }
    let back = image::load_from_memory(&want).unwrap().to_rgb8();
    assert_eq!(back.as_raw(), &img.data, "{name}: round trip");
}

#[test]
fn a_rendered_frame_encodes_as_the_image_crate_does() {
    let scene = Scene::preset_with_overrides(
        Preset::Original,
        &[
            "ocean.n=128".into(),
            "frame.width=301".into(),
            "frame.height=170".into(),
        ],
    )
    .unwrap();
    let frame = render(&scene, View::Shaded).unwrap();
    check("original 301x170", &frame.image);
}

#[test]
fn synthetic_images_encode_as_the_image_crate_does() {
    let mut rng = Rng::new(5);
    let noise: Vec<[u8; 3]> = (0..700 * 90)
        .map(|_| [0, 1, 2].map(|_| rng.uniform(0.0, 256.0) as u8))
        .collect();
    // Flat areas (long zero runs once filtered), smooth ramps, hard edges, noise (which
    // falls back to stored blocks), and sizes around the 8-byte groups and row groups.
    check("flat", &image(640, 100, |_, _| [40, 50, 60]));
    check(
        "ramp",
        &image(333, 77, |x, y| [x as u8, y as u8, (x ^ y) as u8]),
    );
    check(
        "bands",
        &image(1920, 65, |x, y| {
            if (x / 37 + y / 5) % 2 == 0 {
                [0, 0, 0]
            } else {
                [255, 200, 7]
            }
        }),
    );
    let noisy = image(700, 90, |x, y| noise[(y * 700 + x) as usize]);
    check("noise", &noisy);
    // Stored: compressing noise did not pay, so the file outgrows the pixels.
    assert!(reference(&noisy).len() > noisy.data.len());
    for (w, h) in [(1, 1), (1, 40), (2, 3), (7, 33), (8, 64), (11, 31)] {
        check(
            &format!("{w}x{h}"),
            &image(w, h, |x, y| [x as u8 * 9, y as u8, 3]),
        );
    }
}
