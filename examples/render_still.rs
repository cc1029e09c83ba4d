//! Render the default storm to `still.png` through the library API.
//!
//! `cargo run --release --example render_still`

fn main() -> Result<(), stormsea::Error> {
    let scene = stormsea::Preset::Storm.scene();
    let frame = stormsea::render(&scene, stormsea::View::Shaded)?;
    stormsea::output::write_png("still.png".as_ref(), &frame.image)?;
    println!(
        "{}x{}: {} triangles in {:.2} s",
        frame.image.width,
        frame.image.height,
        frame.stats.triangles,
        frame.stats.times.total().as_secs_f64()
    );
    Ok(())
}
