//! The direct-lighting scene: every unbiased estimator converges to the
//! exact image, with point or spherical lights, and shadow rays are traced
//! only for selected samples.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::mis::MisWeights;
use ris::reuse::ReuseWeights;
use ris_cli::lighting::{Method, Reuse, Scene, Seen, Visibility, luminance};

/// The side of the test images: 10 × 10 sees the ground, four of the five
/// occluders (13 pixels) and, with spherical lights, three lights.
const SIZE: usize = 10;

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
            Method::Reuse(Reuse {
                candidates: 8,
                neighbours: 3,
                radius: 2.0,
                cap: 20,
                weights: ReuseWeights::Z,
                temporal: false,
                visibility: Visibility::Off,
                boiling: None,
                permutation: false,
                presample: None,
            }),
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
/// other, BSDF candidates that hit them, lights seen by the camera).
fn scenes() -> [(&'static str, Scene); 2] {
    [
        ("points", Scene::new(16, 3)),
        ("spheres", Scene::new(16, 3).with_light_radius(0.25)),
    ]
}

/// Each unbiased estimator's per-pixel mean over 400 independent renders
/// (64 spp, seeds 0…399) of a 10×10 image agrees with the reference within
/// 4.5 standard errors of the mean, in luminance, at every pixel that sees
/// a surface, the ground or an occluder (13 of them), in both scenes (but
/// for constant MIS weights with point lights, which converge to half of
/// it); the 3 pixels that see a spherical light equal the reference's
/// emission in every render. A 4.5σ bound has a false-alarm rate of 6.8e-6
/// per pixel; over the 100 + 97 surface pixels of the two scenes and 6
/// estimators, 8.0e-3. Renders of different seeds are
/// independent, so the per-pixel variance across them is valid even for
/// reuse, whose pixels are correlated within a render. The point-light
/// reference is exact; the spherical one is exact for unoccluded lights
/// and stratified over 64 × 64 cells of each partially occluded light's
/// cone, whose error (of order 4096^-3/4 ≈ 2e-3 of a penumbra light's
/// share) is far below the bound. Light sampling is heavy-tailed here: on
/// the ground a near light that carries half a pixel's light is picked
/// with probability 0.014, and on the occluders, which turn away from
/// most of the power, a light that carries a third to a half of it with
/// probability as low as 0.0025 (pixel 50, on the smallest occluder) or
/// 0.0063 (pixels 38 and 47). So every render averages 64 spp: each
/// pixel's 25 600 samples then meet the rarest such light about 60 times
/// (the others 160 to 360 times), enough for the normal bound to hold,
/// where 400 single samples may meet it never.
#[test]
fn unbiased_estimators_converge_to_the_reference() {
    for (scene_name, scene) in scenes() {
        let exact = scene.reference_with_strata(SIZE, SIZE, 64, &|_, _| {});
        let seen: Vec<Seen> = (0..SIZE * SIZE)
            .map(|p| scene.seen(p % SIZE, p / SIZE, SIZE, SIZE))
            .collect();
        let occluder = |s: &Seen| matches!(s, Seen::Surface(x) if x.occluder.is_some());
        let light = |s: &Seen| matches!(s, Seen::Light(_));
        assert_eq!(seen.iter().filter(|s| occluder(s)).count(), 13);
        let lights = if scene.has_area_lights() { 3 } else { 0 };
        assert_eq!(seen.iter().filter(|s| light(s)).count(), lights);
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
                let image = scene.render(method, SIZE, SIZE, 64, seed);
                for p in (0..SIZE * SIZE).filter(|&p| light(&seen[p])) {
                    assert_eq!(image.pixels[p], exact.pixels[p], "{scene_name}, {name}");
                }
                for (p, px) in image.pixels.iter().enumerate() {
                    let l = luminance(*px);
                    sum[p] += l;
                    squares[p] += l * l;
                }
            }
            for p in (0..SIZE * SIZE).filter(|&p| !light(&seen[p])) {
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

/// Visibility is traced only for selected samples, at the pixels that see
/// a surface, never M per pixel and never where the camera sees a light:
/// light sampling traces exactly surface pixels × spp shadow rays, and
/// every other method spp × K per surface pixel (K = 1 but for RIS with K
/// draws) where every light lies wholly above the surface's tangent plane
/// (every candidate's target is positive, so that one is selected), and at
/// most that elsewhere, where an estimate whose candidates all lie below
/// the horizon selects nothing and traces nothing. Reuse traces one ray
/// per surface pixel and spp, for its final sample only. The images
/// include occluder pixels with lights below their horizon, and light
/// pixels with spherical lights.
#[test]
fn shadow_rays_are_counted_per_selected_sample() {
    let (w, h, spp) = (12, 10, 3);
    for scene in [Scene::new(100, 4), Scene::new(20, 4).with_light_radius(0.2)] {
        let seen: Vec<Seen> = (0..w * h).map(|p| scene.seen(p % w, p / w, w, h)).collect();
        let surfaces: Vec<_> = seen
            .iter()
            .filter_map(|s| match s {
                Seen::Surface(x) => Some(*x),
                _ => None,
            })
            .collect();
        let lit_by_all = |x: &ris_cli::lighting::Surface| {
            scene.lights().iter().all(|l| {
                let height: f64 = (0..3)
                    .map(|c| (l.position[c] - x.point[c]) * x.normal[c])
                    .sum();
                height > l.radius
            })
        };
        let always = surfaces.iter().filter(|x| lit_by_all(x)).count();
        let on_occluders = |all: bool| {
            let kind = |x: &&_| lit_by_all(x) == all;
            surfaces
                .iter()
                .filter(|x| x.occluder.is_some())
                .filter(kind)
                .count()
        };
        // Occluder pixels with some light below their horizon, where RIS
        // may select nothing.
        assert!(on_occluders(false) > 0);
        let lights = seen.iter().filter(|s| matches!(s, Seen::Light(_))).count();
        assert_eq!(lights > 0, scene.has_area_lights());
        assert_eq!(surfaces.len() + lights, w * h);
        for (name, method) in methods() {
            let image = scene.render(method, w, h, spp, 5);
            let k = match method {
                Method::RisK { draws, .. } => draws,
                _ => 1,
            };
            let (least, most) = ((always * spp * k) as u64, (surfaces.len() * spp * k) as u64);
            if method == Method::LightSampling {
                assert_eq!(image.shadow_rays, most, "{name}");
            }
            assert!(
                (least..=most).contains(&image.shadow_rays),
                "{name}: {} not in {least}..={most}",
                image.shadow_rays
            );
        }
    }
    // Point lights: one ray per light at every pixel, which all see a
    // surface.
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
/// for a sphere above the horizon), θ and α about the surface's normal.
/// 200 000 samples each at 6 shading points, 3 on the ground and 3 on
/// occluders, the light wholly above each one's tangent plane, checked
/// within 4.5 standard errors (false-alarm rate 6.8e-6 each, 8.2e-5 for
/// the twelve).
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
    let ground = [(0, 0), (7, 6), (2, 8)];
    let occluders = [(5, 2), (3, 3), (8, 3)];
    for (i, pixel) in ground.into_iter().chain(occluders).enumerate() {
        let x = scene.shading_point(pixel.0, pixel.1, SIZE, SIZE).unwrap();
        assert_eq!(x.occluder.is_some(), i >= ground.len(), "{pixel:?}");
        let to: Vec<f64> = (0..3).map(|c| light.position[c] - x.point[c]).collect();
        let d2: f64 = to.iter().map(|t| t * t).sum();
        let height: f64 = (0..3).map(|c| to[c] * x.normal[c]).sum();
        assert!(
            height > light.radius,
            "{pixel:?}: {height}, below the horizon"
        );
        let (mean, error) = mean_and_error(&mut || match scene.sample_bsdf(x, &mut rng) {
            Some(y) => scene.light_pdf(x, &y) / scene.bsdf_pdf(x, &y),
            None => 0.0,
        });
        assert!(
            (mean - 1.0).abs() <= 4.5 * error,
            "{pixel:?}: {mean} ± {error}"
        );
        let form_factor = light.radius * light.radius / d2 * height / d2.sqrt();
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
/// scene (a measurement of quality, not of time): at 16 spp on 64×64 with
/// 1000 lights (16 rays per surface pixel for light sampling, at most that
/// for the others), RIS with M = 32 and reuse have less than half
/// light sampling's MSE. Measured: about 0.013× and 0.034×; an MSE over 4096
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
            Method::Reuse(Reuse {
                candidates: 32,
                neighbours: 5,
                radius: 10.0,
                cap: 20,
                weights: ReuseWeights::Z,
                temporal: false,
                visibility: Visibility::Off,
                boiling: None,
                permutation: false,
                presample: None,
            }),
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
/// the total luminance of the pixels that see a surface (the 14 that see
/// a light show its emission in both) relative to the reference's
/// measured 0.98 ± 0.011 for 1/Z and 0.77 ± 0.008 for 1/ΣM. Each is
/// checked within 4.5 standard errors of its expectation (1, and below 1)
/// (false-alarm rate 6.8e-6 each); the biased one is about 30σ below 1.
#[test]
fn biased_reuse_darkens_spherical_lights() {
    let scene = Scene::new(16, 3).with_light_radius(0.25);
    let size = 32;
    let reference = scene.reference(size, size);
    let surface: Vec<bool> = (0..size * size)
        .map(|p| {
            scene
                .shading_point(p % size, p / size, size, size)
                .is_some()
        })
        .collect();
    assert_eq!(surface.iter().filter(|s| !**s).count(), 14);
    let total = |image: &ris_cli::lighting::Image| {
        let lit = image.pixels.iter().zip(&surface).filter(|(_, s)| **s);
        lit.map(|(p, _)| luminance(*p)).sum::<f64>()
    };
    let reference_total = total(&reference);
    for biased in [false, true] {
        let method = Method::Reuse(Reuse {
            candidates: 8,
            neighbours: 5,
            radius: 10.0,
            cap: 20,
            weights: if biased {
                ReuseWeights::Constant
            } else {
                ReuseWeights::Z
            },
            temporal: false,
            visibility: Visibility::Off,
            boiling: None,
            permutation: false,
            presample: None,
        });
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
