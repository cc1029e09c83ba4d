//! The kernels compiled for AVX-512 and AVX2 and their baseline (SSE2) builds give the same
//! frame, bit for bit (on a CPU without them the runs take the builds it has).

use stormsea::{render, Preset, Scene, View};

#[test]
fn avx512_avx2_and_baseline_builds_render_identical_frames() {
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
        // The vertex stage's AVX-512 build (where the CPU has it) against AVX2.
        stormsea::lane::set_no_avx512(true);
        assert!(!stormsea::lane::has_avx512());
        let avx2 = render(&scene, View::Shaded).unwrap();
        stormsea::lane::set_no_avx512(false);
        stormsea::lane::set_baseline_only(true);
        assert!(!stormsea::lane::has_avx2() && !stormsea::lane::has_avx512());
        let base = render(&scene, View::Shaded).unwrap();
        stormsea::lane::set_baseline_only(false);
        assert!(
            auto.image.data == avx2.image.data,
            "{preset:?}: the AVX-512 build changed the image"
        );
        assert!(
            avx2.image.data == base.image.data,
            "{preset:?}: the AVX2 build changed the image"
        );
    }
}

#[test]
fn avx2_kernels_call_no_intrinsic_out_of_line() {
    // A lane operation left as a call inside an AVX2 kernel (for instance in a closure the
    // compiler kept as a function of its own, compiled without AVX2) passes every vector
    // through memory: stage 1 ran half again as long so. The optimized binary must hold no call to a `core::arch` intrinsic
    // but the CPU feature check's `xgetbv`.
    if cfg!(debug_assertions) || !cfg!(target_arch = "x86_64") {
        eprintln!("only an optimized x86-64 build inlines its intrinsics: nothing to check");
        return;
    }
    let out = match std::process::Command::new("objdump")
        .args(["-d", "--no-show-raw-insn", env!("CARGO_BIN_EXE_stormsea")])
        .output()
    {
        Ok(o) if o.status.success() => o,
        _ => {
            eprintln!("objdump (binutils) is not installed: nothing to check");
            return;
        }
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let calls: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("call") && l.contains("core_arch") && !l.contains("xgetbv"))
        .collect();
    assert!(
        calls.is_empty(),
        "{} out-of-line intrinsic calls, first: {:?}",
        calls.len(),
        calls.first()
    );
}
