//! The direct-lighting scene: every unbiased estimator converges to the
//! exact image, and shadow rays are traced only for selected samples.

use ris::problems::lighting::{Method, Scene, luminance};

const SIZE: usize = 8;

fn methods() -> [(&'static str, Method); 4] {
    [
        ("light sampling", Method::LightSampling),
        ("ris", Method::Ris { candidates: 8 }),
        (
            "ris-k",
            Method::RisK {
                candidates: 8,
                draws: 4,
            },
        ),
        (
            "reuse",
            Method::Reuse {
                candidates: 8,
                neighbours: 3,
                radius: 2.0,
                cap: 160,
                biased: false,
            },
        ),
    ]
}

/// Each unbiased estimator's per-pixel mean over 400 independent renders
/// (1 spp, seeds 0…399) of an 8×8 image with 16 lights agrees with the
/// exact image (every light, with visibility) within 4.5 standard errors
/// of the mean, in luminance. A 4.5σ bound has a false-alarm rate of
/// 6.8e-6 per pixel; over 64 pixels and 4 estimators, 1.7e-3. Renders of
/// different seeds are independent, so the per-pixel variance across them
/// is valid even for reuse, whose pixels are correlated within a render.
#[test]
fn unbiased_estimators_converge_to_the_exact_image() {
    let scene = Scene::new(16, 3);
    let exact = scene.reference(SIZE, SIZE);
    let renders = 400;
    for (name, method) in methods() {
        let mut sum = vec![0.0; SIZE * SIZE];
        let mut squares = vec![0.0; SIZE * SIZE];
        for seed in 0..renders {
            let image = scene.render(method, SIZE, SIZE, 1, seed);
            for (p, px) in image.pixels.iter().enumerate() {
                let l = luminance(*px);
                sum[p] += l;
                squares[p] += l * l;
            }
        }
        for p in 0..SIZE * SIZE {
            let n = renders as f64;
            let mean = sum[p] / n;
            let variance = (squares[p] - n * mean * mean) / (n - 1.0);
            let sigma = (variance / n).sqrt();
            let truth = luminance(exact.pixels[p]);
            assert!(
                (mean - truth).abs() <= 4.5 * sigma + 1e-12 * truth,
                "{name}, pixel {p}: {mean} ± {sigma} against {truth}"
            );
        }
    }
}

/// Visibility is traced only for selected samples: pixels × spp × K shadow
/// rays (K = 1 but for RIS with K draws), never M per pixel. Reuse traces
/// one ray per pixel and spp, for its final sample only.
#[test]
fn shadow_rays_are_counted_per_selected_sample() {
    let scene = Scene::new(100, 4);
    let (w, h, spp) = (12, 10, 3);
    let pixels = (w * h * spp) as u64;
    for (name, method) in methods() {
        let image = scene.render(method, w, h, spp, 5);
        let k = match method {
            Method::RisK { draws, .. } => draws as u64,
            _ => 1,
        };
        assert_eq!(image.shadow_rays, pixels * k, "{name}");
    }
    let reference = scene.reference(w, h);
    assert_eq!(reference.shadow_rays, (w * h * 100) as u64);
}

/// Renders are bit-identical for a seed on one and two threads.
#[test]
fn renders_do_not_depend_on_the_thread_count() {
    let scene = Scene::new(50, 6);
    for (name, method) in methods() {
        let render = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| scene.render(method, 9, 7, 2, 8))
        };
        assert_eq!(render(1), render(2), "{name}");
    }
}

/// RIS and reuse lower the error at equal shadow-ray count on the full
/// scene (a measurement of quality, not of time): at 16 rays per pixel on
/// 64×64 with 1000 lights, RIS with M = 32 and reuse have less than half
/// light sampling's MSE. Measured: about 0.09× and 0.03×; an MSE over 4096
/// pixels has a relative standard error of a few percent, so the 0.5 bound
/// is many standard errors away. The seed is fixed.
#[test]
fn ris_lowers_the_error_at_equal_shadow_rays() {
    let scene = Scene::new(1000, 1);
    let exact = scene.reference(64, 64);
    let is = scene
        .render(Method::LightSampling, 64, 64, 16, 2)
        .mse(&exact);
    let ris = scene
        .render(Method::Ris { candidates: 32 }, 64, 64, 16, 2)
        .mse(&exact);
    let reuse = scene
        .render(
            Method::Reuse {
                candidates: 32,
                neighbours: 5,
                radius: 10.0,
                cap: 640,
                biased: false,
            },
            64,
            64,
            16,
            2,
        )
        .mse(&exact);
    assert!(ris < 0.5 * is, "{ris} vs {is}");
    assert!(reuse < 0.5 * is, "{reuse} vs {is}");
}
