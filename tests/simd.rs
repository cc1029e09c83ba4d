//! The kernels compiled for AVX2 and their baseline (SSE2) builds give the same frame, bit
//! for bit (on a CPU without AVX2 both runs take the baseline build).

use stormsea::{render, Preset, Scene, View};

#[test]
fn avx2_and_baseline_builds_render_identical_frames() {
    for preset in [Preset::Original, Preset::Storm] {
        let scene = Scene::preset_with_overrides(
            preset,
            &[
                "ocean.n=256".into(),
                "frame.width=320".into(),
                "frame.height=180".into(),
            ],
        )
        .unwrap();
        stormsea::lane::set_baseline_only(false);
        let auto = render(&scene, View::Shaded).unwrap();
        stormsea::lane::set_baseline_only(true);
        assert!(!stormsea::lane::has_avx2());
        let base = render(&scene, View::Shaded).unwrap();
        stormsea::lane::set_baseline_only(false);
        assert!(
            auto.image.data == base.image.data,
            "{preset:?}: the AVX2 build changed the image"
        );
    }
}
