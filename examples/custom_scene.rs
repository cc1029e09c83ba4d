//! Render a scene from TOML text with overrides: a calmer sea at dawn, integer hash.
//!
//! `cargo run --release --example custom_scene`

fn main() -> Result<(), stormsea::Error> {
    let text = r#"
        base = "storm"
        time = 4.0
        [frame]
        width = 960
        height = 540
        [waves]
        amplitude = [5.0, 2.5, 1.7, 0.8, 0.4]
        wavelength = [200.0, 100.0, 55.0, 30.0, 16.0]
        speed = [10.5, 7.5, 5.5, 4.2, 3.0]
        direction = [[0.85, 0.52], [0.92, 0.38], [0.78, 0.62], [1.0, 0.1], [0.88, 0.47]]
    "#;
    let scene = stormsea::Scene::from_toml_with_overrides(
        text,
        &["noise.hash=integer".into(), "clouds.count=40".into()],
    )?;
    let frame = stormsea::render(&scene, stormsea::View::Shaded)?;
    stormsea::output::write_png("custom.png".as_ref(), &frame.image)?;
    println!("wrote custom.png");
    Ok(())
}
