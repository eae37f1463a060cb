//! Emissive meshes in the demo: light sampling, RIS and MIS converge per
//! pixel to the reference with triangle lights, and the reference of a
//! one-triangle light is its integral.
//!
//! Bonferroni count of this file's statistical checks: 4 methods × 98
//! surface pixels (4.5σ, 8.9e-6 each as Student's t with 399 degrees of
//! freedom, 3.5e-3 together) and 2 × 4 points of the one-triangle light
//! (4.5σ, 1.0e-5 each with 255 degrees of freedom, 8.3e-5 together): a
//! false alarm anywhere has probability at most 3.6e-3.

mod binary;

use std::f64::consts::PI;
use std::fs;

use binary::scratch;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::batch::Moments;
use ris::mis::MisWeights;
use ris::reuse::ReuseWeights;
use ris_cli::lighting::{
    Frames, LightPoint, Method, Reuse, Scene, Seen, Surface, Visibility, luminance,
};
use ris_cli::scene_file::SceneFile;

/// The side of the per-pixel test images.
const SIZE: usize = 10;

/// Mean and standard error of the mean of `xs` (the library's
/// `Moments`).
fn mean_and_error(xs: &[f64]) -> (f64, f64) {
    let mut m = Moments::new();
    for &x in xs {
        m.add(x);
    }
    let variance = m.sample_variance().expect("at least two values");
    (m.mean(), (variance / m.count() as f64).sqrt())
}

/// The reference at pixel `p` of the test image: the mean of 16
/// independent `direct_light` estimates of 128 × 128 samples each, and
/// its standard error.
fn reference_at(scene: &Scene, x: Surface, p: usize) -> (f64, f64) {
    let runs: Vec<f64> = (0..16)
        .map(|r| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64((p * 16 + r) as u64);
            luminance(scene.direct_light(x, 128, &mut 0, &mut rng))
        })
        .collect();
    mean_and_error(&runs)
}

/// Light sampling, RIS (M = 8), RIS over light and BSDF candidates under
/// the balance heuristic, and spatiotemporal reuse (pairwise weights)
/// over three frames of moving bulbs converge per pixel to the last
/// frame's reference on the scene of emissive meshes (8 bulbs of 400
/// triangles in all, the torus occluding): each one's mean over 400
/// independent renders of 16 spp (chains, for reuse) of a 10 × 10 image
/// of the last frame is within 4.5 standard errors of the reference at
/// every pixel that sees a surface, and the pixels that see a bulb show
/// its radiance in every render. The error combines the renders' standard
/// error and the reference's, the latter from 16 independent estimates of
/// 16 384 guided samples each and below a fifth of the former at every
/// pixel (checked; at most 0.071 measured), so that the renders' part
/// carries the statistic: a 4.5σ bound has a false-alarm rate of 8.9e-6
/// per pixel (Student's t with 399 degrees of freedom). Measured worst
/// |z|: 2.50, 2.86, 2.32 and 2.52.
#[test]
fn estimators_converge_to_the_reference_with_triangle_lights() {
    let first = Scene::with_mesh_lights(400, 2);
    let frames = Frames {
        count: 3,
        motion: true,
    };
    let scene = first.at_frame(2);
    let seen: Vec<Seen> = (0..SIZE * SIZE)
        .map(|p| scene.seen(p % SIZE, p / SIZE, SIZE, SIZE))
        .collect();
    let on_torus = seen
        .iter()
        .filter(|s| matches!(s, Seen::Surface(x) if x.triangle.is_some()))
        .count();
    let bulbs = seen.iter().filter(|s| matches!(s, Seen::Light(_))).count();
    eprintln!("torus pixels {on_torus}, bulb pixels {bulbs}");
    let reference: Vec<Option<(f64, f64)>> = (0..SIZE * SIZE)
        .map(|p| seen[p].surface().map(|x| reference_at(&scene, x, p)))
        .collect();
    let methods = [
        ("light sampling", Method::LightSampling),
        ("ris", Method::Ris { candidates: 8 }),
        (
            "mis balance",
            Method::Mis {
                light_candidates: 4,
                bsdf_candidates: 4,
                weights: MisWeights::Balance,
            },
        ),
        (
            "spatiotemporal",
            Method::Reuse(Reuse {
                candidates: 8,
                neighbours: 3,
                radius: 2.0,
                cap: 20,
                weights: ReuseWeights::Pairwise,
                temporal: true,
                visibility: Visibility::Off,
                boiling: None,
                permutation: false,
                presample: None,
            }),
        ),
    ];
    let renders = 400;
    for (name, method) in methods {
        let mut values = vec![Vec::new(); SIZE * SIZE];
        for seed in 0..renders as u64 {
            let image = first.render_frames(method, (SIZE, SIZE), 16, frames, seed, &|_, _| {});
            for (p, px) in image.pixels.iter().enumerate() {
                if let Seen::Light(i) = seen[p] {
                    assert_eq!(*px, scene.emitted(i), "{name}, pixel {p}");
                }
                values[p].push(luminance(*px));
            }
        }
        let (mut worst, mut ratio): (f64, f64) = (0.0, 0.0);
        for p in 0..SIZE * SIZE {
            let Some((truth, truth_error)) = reference[p] else {
                continue;
            };
            let (mean, error) = mean_and_error(&values[p]);
            assert!(
                truth_error <= 0.2 * error,
                "{name}, pixel {p}: reference ± {truth_error} against renders ± {error}"
            );
            ratio = ratio.max(truth_error / error);
            let sigma = (error * error + truth_error * truth_error).sqrt();
            let z = (mean - truth).abs() / sigma;
            worst = worst.max(z);
            assert!(
                z <= 4.5,
                "{name}, pixel {p}: {mean} ± {error} against {truth} ± {truth_error}"
            );
        }
        eprintln!("{name}: worst z {worst:.2}, reference error ratio {ratio:.3}");
    }
}

/// The scene of one emitting triangle of radiance (1, 2, 3) over the
/// ground, with `occluder` (a square's two triangles, in OBJ text) below
/// it, read from a scene file.
fn one_triangle_scene(occluder: bool) -> Scene {
    let dir = scratch("meshes", if occluder { "one-occluded" } else { "one" });
    fs::write(
        dir.join("light.obj"),
        "v -0.5 -0.3 1.5\nv 0.7 -0.1 1.2\nv 0.1 0.6 1.6\nf 1 3 2\n",
    )
    .unwrap();
    fs::write(
        dir.join("square.obj"),
        "v -0.2 -0.2 0.6\nv 0.3 -0.2 0.6\nv 0.3 0.3 0.6\nv -0.2 0.3 0.6\nf 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
    let square = if occluder {
        r#"<shape type="obj"><string name="filename" value="square.obj"/><boolean name="face_normals" value="true"/><ref id="grey"/></shape>"#
    } else {
        ""
    };
    let text = format!(
        r#"<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, -4, 4" target="0, 0, 0" up="0, 0, 1"/></transform>
        <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/></film>
    </sensor>
    <bsdf type="diffuse" id="grey"><float name="reflectance" value="0.5"/></bsdf>
    <shape type="rectangle"><transform name="to_world"><scale value="100"/></transform><ref id="grey"/></shape>
    <shape type="obj">
        <string name="filename" value="light.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="diffuse"><float name="reflectance" value="0"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter>
    </shape>
    {square}
</scene>"#
    );
    let path = dir.join("scene.xml");
    fs::write(&path, text).unwrap();
    let scene = SceneFile::read(&path).unwrap().to_scene().unwrap().scene;
    fs::remove_dir_all(dir).unwrap();
    scene
}

/// `∫ f V dA` over the one triangle light at `x`, in luminance, by the
/// midpoint rule on `n²` sub-triangles of its barycentric grid: the
/// unshadowed contribution (the scene's own) and the visibility (the
/// scene's shadow ray) at each centroid, times its area `A / n²`. The
/// integrand is smooth where no shadow edge crosses the light, with an
/// error of order 1/n² there; a shadow edge adds an error of order 1/n
/// of the light's share.
fn brute_force(scene: &Scene, x: Surface, n: usize) -> f64 {
    let meshes = scene.meshes().unwrap();
    let t = meshes.triangles()[0];
    let [v0, _, _] = t.vertices();
    let at = |a: f64, b: f64| {
        [0, 1, 2].map(|k| v0[k] + a / n as f64 * t.edges[0][k] + b / n as f64 * t.edges[1][k])
    };
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n - i {
            // The upright cell (i, j) and, but on the diagonal, the
            // inverted one beside it, each of area A/n².
            let mut cells = vec![(i as f64 + 1.0 / 3.0, j as f64 + 1.0 / 3.0)];
            if i + j + 1 < n {
                cells.push((i as f64 + 2.0 / 3.0, j as f64 + 2.0 / 3.0));
            }
            for (a, b) in cells {
                let y = LightPoint {
                    light: 0,
                    point: at(a, b),
                };
                if scene.visible(x, &y, &mut 0) {
                    sum += luminance(scene.unshadowed(x, &y));
                }
            }
        }
    }
    sum * t.area / (n * n) as f64
}

/// The reference light of one emitting triangle is its integral: at four
/// points of the ground, unoccluded and under an occluding square (in its
/// penumbra and beside it), the mean of 256 independent `direct_light`
/// estimates of 64 × 64 samples agrees with a midpoint rule over 1 000²
/// sub-triangles within 4.5 of its standard errors (1.0e-5 as Student's t
/// with 255 degrees of freedom) plus the rule's error, 1e-3 of the value
/// (at the deepest penumbra point the rules of 1 000² and 3 000² cells
/// differ by 3e-5 of it). Unoccluded, the rule agrees with the closed
/// form of the one-sided irradiance (Lambert's formula, `E = (L/2) Σ θ_k
/// n·γ_k` over the edges) to 1e-6 relatively, so that the rule itself is
/// checked.
#[test]
fn the_reference_of_one_triangle_is_its_integral() {
    let points = [
        [0.0, 0.0, 0.0],
        [0.05, 0.1, 0.0],
        [0.5, 0.4, 0.0],
        [-1.5, 1.0, 0.0],
    ];
    for occluded in [false, true] {
        let scene = one_triangle_scene(occluded);
        let t = scene.meshes().unwrap().triangles()[0];
        assert!(t.normal[2] < 0.0, "the light faces the ground");
        for (k, point) in points.into_iter().enumerate() {
            let x = Surface::ground(point);
            let runs: Vec<f64> = (0..256)
                .map(|r| {
                    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1000 * k as u64 + r);
                    luminance(scene.direct_light(x, 64, &mut 0, &mut rng))
                })
                .collect();
            let (estimate, error) = mean_and_error(&runs);
            let exact = brute_force(&scene, x, 1000);
            if !occluded {
                let lambert = 0.5 / PI * luminance([1.0, 2.0, 3.0]) * lambert(x, t.vertices());
                assert!(
                    (exact - lambert).abs() <= 1e-6 * lambert,
                    "{point:?}: {exact} vs {lambert}"
                );
            }
            eprintln!("{occluded} {point:?}: {estimate} ± {error} vs {exact}");
            assert!(
                (estimate - exact).abs() <= 4.5 * error + 1e-3 * exact,
                "{occluded}, {point:?}: {estimate} ± {error} vs {exact}"
            );
        }
    }
}

/// Lambert's formula for the irradiance at `x` (normal +z) from a polygon
/// of unit radiance wholly above its horizon: `E = (1/2) |Σ_k θ_k n ·
/// γ_k|`, θ_k the angle the edge k subtends at x and γ_k the unit normal
/// of the plane through x and the edge (the absolute value takes either
/// winding). The reflected radiance is `(ρ/π) L E`.
fn lambert(x: Surface, v: [[f64; 3]; 3]) -> f64 {
    let unit = |a: [f64; 3]| {
        let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        a.map(|c| c / l)
    };
    let r: Vec<[f64; 3]> = v
        .iter()
        .map(|p| unit([0, 1, 2].map(|k| p[k] - x.point[k])))
        .collect();
    let mut sum = 0.0;
    for k in 0..3 {
        let (a, b) = (r[k], r[(k + 1) % 3]);
        let cross = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        let theta = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            .clamp(-1.0, 1.0)
            .acos();
        sum += theta * unit(cross)[2];
    }
    0.5 * sum.abs()
}

/// The reference of the 10 080-triangle scene is converged: at 32 × 32,
/// half the mean squared difference between the reference and a second,
/// independently seeded one (the reference's own variance, averaged over
/// pixels and channels) is below 1 % of light sampling's MSE at 64 spp
/// (measured: 0.0011). Both MSEs are means over 3 072 pixel channels, of
/// relative standard error a few percent, far from the bound.
#[test]
fn the_mesh_reference_is_converged() {
    let scene = Scene::with_mesh_lights(10_000, 1);
    let (w, h) = (32, 32);
    let reference = scene.reference(w, h);
    let mut other = reference.clone();
    for p in 0..w * h {
        if let Some(x) = scene.seen(p % w, p / w, w, h).surface() {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(p as u64);
            other.pixels[p] = scene.direct_light(x, 16, &mut 0, &mut rng);
        }
    }
    let own = reference.mse(&other) / 2.0;
    let is = scene
        .render(Method::LightSampling, w, h, 64, 5)
        .mse(&reference);
    eprintln!(
        "reference variance {own:.4e}, light sampling at 64 spp {is:.4e}, ratio {:.5}",
        own / is
    );
    assert!(own > 0.0 && own < 0.01 * is, "{own} vs {is}");
}
