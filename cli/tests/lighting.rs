//! The direct-lighting scene: every unbiased estimator converges to the
//! exact image, with point or spherical lights, and shadow rays are traced
//! only for selected samples.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::mis::MisWeights;
use ris::reuse::ReuseWeights;
use ris_cli::lighting::{Method, Scene, luminance};

const SIZE: usize = 8;

fn methods() -> [(&'static str, Method); 6] {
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
                cap: 20,
                weights: ReuseWeights::Z,
            },
        ),
        (
            "mis balance",
            Method::Mis {
                light_candidates: 4,
                bsdf_candidates: 4,
                weights: MisWeights::Balance,
            },
        ),
        (
            "mis constant",
            Method::Mis {
                light_candidates: 4,
                bsdf_candidates: 4,
                weights: MisWeights::Constant,
            },
        ),
    ]
}

/// The two scenes every estimator runs on: 16 point lights, and the same
/// lights as spheres of radius 0.25 (penumbrae, lights occluding each
/// other, BSDF candidates that hit them).
fn scenes() -> [(&'static str, Scene); 2] {
    [
        ("points", Scene::new(16, 3)),
        ("spheres", Scene::new(16, 3).with_light_radius(0.25)),
    ]
}

/// Each unbiased estimator's per-pixel mean over 400 independent renders
/// (16 spp, seeds 0…399) of an 8×8 image agrees with the reference within
/// 4.5 standard errors of the mean, in luminance, in both scenes (but for
/// constant MIS weights with point lights, which converge to half of it). A 4.5σ
/// bound has a false-alarm rate of 6.8e-6 per pixel; over 64 pixels, 6
/// estimators and 2 scenes, 5.2e-3. Renders of different seeds are
/// independent, so the per-pixel variance across them is valid even for
/// reuse, whose pixels are correlated within a render. The point-light
/// reference is exact; the spherical one is exact for unoccluded lights
/// and stratified over 64 × 64 cells of each partially occluded light's
/// cone, whose error (of order 4096^-3/4 ≈ 2e-3 of a penumbra light's
/// share) is far below the bound. Light sampling is heavy-tailed here (a
/// near light that carries half a pixel's light is picked with
/// probability 0.014), so every render averages 16 spp: each pixel's 6400
/// samples then meet such a light about 90 times, enough for the normal
/// bound to hold, where 400 single samples may meet it never.
#[test]
fn unbiased_estimators_converge_to_the_reference() {
    for (scene_name, scene) in scenes() {
        let exact = scene.reference_with_strata(SIZE, SIZE, 64, &|_, _| {});
        let renders = 400;
        for (name, method) in methods() {
            // Constant weights need every source to reach every light, and
            // BSDF sampling never meets a point light: its share M_B/M of
            // the light is lost, so the expected image is M_L/M = 1/2 of
            // the reference (the bias the balance heuristic avoids).
            let expected = if scene_name == "points" && name == "mis constant" {
                0.5
            } else {
                1.0
            };
            let mut sum = vec![0.0; SIZE * SIZE];
            let mut squares = vec![0.0; SIZE * SIZE];
            for seed in 0..renders {
                let image = scene.render(method, SIZE, SIZE, 16, seed);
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
                let truth = expected * luminance(exact.pixels[p]);
                assert!(
                    (mean - truth).abs() <= 4.5 * sigma + 1e-12 * truth,
                    "{scene_name}, {name}, pixel {p}: {mean} ± {sigma} against {truth}"
                );
            }
        }
    }
}

/// Visibility is traced only for selected samples: pixels × spp × K shadow
/// rays (K = 1 but for RIS with K draws), never M per pixel. Reuse traces
/// one ray per pixel and spp, for its final sample only.
#[test]
fn shadow_rays_are_counted_per_selected_sample() {
    let (w, h, spp) = (12, 10, 3);
    let pixels = (w * h * spp) as u64;
    for scene in [Scene::new(100, 4), Scene::new(20, 4).with_light_radius(0.2)] {
        for (name, method) in methods() {
            let image = scene.render(method, w, h, spp, 5);
            let k = match method {
                Method::RisK { draws, .. } => draws as u64,
                _ => 1,
            };
            assert_eq!(image.shadow_rays, pixels * k, "{name}");
        }
    }
    let reference = Scene::new(100, 4).reference(w, h);
    assert_eq!(reference.shadow_rays, (w * h * 100) as u64);
}

/// Renders are bit-identical for a seed on one and two threads.
#[test]
fn renders_do_not_depend_on_the_thread_count() {
    for scene in [Scene::new(50, 6), Scene::new(10, 6).with_light_radius(0.2)] {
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
}

/// The two sources' densities are normalised and agree with each other:
/// for a single spherical light of radius 0.25, the mean of
/// `p_L(y)/p_B(y)` over BSDF samples that hit it is `∫ p_L dA = 1`, and
/// the mean of `p_B(y)/p_L(y)` over light samples is
/// `∫_cone cos θ/π dω = sin²θ_max cos α`, the sphere's form factor (exact
/// for a sphere above the horizon). 200 000 samples each at 5 shading
/// points, checked within 4.5 standard errors (false-alarm rate 6.8e-6
/// each, 6.8e-5 for the ten).
#[test]
fn light_and_bsdf_densities_are_normalised() {
    use ris_cli::lighting::LightPoint;
    let scene = Scene::new(1, 9).with_light_radius(0.25);
    let light = scene.lights()[0];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(10);
    let n = 200_000;
    let mean_and_error = |values: &mut dyn FnMut() -> f64| {
        let (mut sum, mut squares) = (0.0, 0.0);
        for _ in 0..n {
            let v = values();
            sum += v;
            squares += v * v;
        }
        let mean = sum / n as f64;
        let variance = (squares / n as f64 - mean * mean) * n as f64 / (n as f64 - 1.0);
        (mean, (variance / n as f64).sqrt())
    };
    for pixel in [(0, 0), (7, 3), (4, 4), (2, 6), (7, 7)] {
        let x = scene.shading_point(pixel.0, pixel.1, SIZE, SIZE).unwrap();
        let (mean, error) = mean_and_error(&mut || match scene.sample_bsdf(x, &mut rng) {
            Some(y) => scene.light_pdf(x, &y) / scene.bsdf_pdf(x, &y),
            None => 0.0,
        });
        assert!(
            (mean - 1.0).abs() <= 4.5 * error,
            "{pixel:?}: {mean} ± {error}"
        );
        let to = [
            light.position[0] - x[0],
            light.position[1] - x[1],
            light.position[2] - x[2],
        ];
        let d2 = to[0] * to[0] + to[1] * to[1] + to[2] * to[2];
        let form_factor = light.radius * light.radius / d2 * to[2] / d2.sqrt();
        let (mean, error) = mean_and_error(&mut || {
            let y: LightPoint = scene.sample_light(x, &mut rng);
            scene.bsdf_pdf(x, &y) / scene.light_pdf(x, &y)
        });
        assert!(
            (mean - form_factor).abs() <= 4.5 * error,
            "{pixel:?}: {mean} ± {error} against {form_factor}"
        );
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
                cap: 20,
                weights: ReuseWeights::Z,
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

/// With spherical lights a neighbour can see a point of a light from
/// behind, where its target is 0: reuse normalised by 1/ΣM then darkens
/// the image, and by 1/Z it does not. Over 40 renders (seeds 0…39, 4 spp,
/// 32×32, 16 lights of radius 0.25, M = 8, 5 neighbours within 10 pixels)
/// the image's total luminance relative to the reference's measured
/// 1.00 ± 0.017 for 1/Z and 0.81 ± 0.013 for 1/ΣM. Each is checked within
/// 4.5 standard errors of its expectation (1, and below 1) (false-alarm
/// rate 6.8e-6 each); the biased one is about 14σ below 1.
#[test]
fn biased_reuse_darkens_spherical_lights() {
    let scene = Scene::new(16, 3).with_light_radius(0.25);
    let size = 32;
    let reference = scene.reference(size, size);
    let total =
        |image: &ris_cli::lighting::Image| image.pixels.iter().map(|p| luminance(*p)).sum::<f64>();
    let reference_total = total(&reference);
    for biased in [false, true] {
        let method = Method::Reuse {
            candidates: 8,
            neighbours: 5,
            radius: 10.0,
            cap: 20,
            weights: if biased {
                ReuseWeights::Constant
            } else {
                ReuseWeights::Z
            },
        };
        let ratios: Vec<f64> = (0..40)
            .map(|seed| total(&scene.render(method, size, size, 4, seed)) / reference_total)
            .collect();
        let n = ratios.len() as f64;
        let mean = ratios.iter().sum::<f64>() / n;
        let variance = ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let error = (variance / n).sqrt();
        if biased {
            assert!(mean < 1.0 - 4.5 * error, "1/ΣM: {mean} ± {error}");
        } else {
            assert!((mean - 1.0).abs() <= 4.5 * error, "1/Z: {mean} ± {error}");
        }
    }
}
