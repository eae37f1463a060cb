//! The 1/Z weighting's heavy tails in the demo (issue 25, item 6): why its
//! MSE can rise with the samples per pixel while pairwise MIS falls
//! steadily. `ReuseWeights::Z` documents the cause; `tests/reuse_law.rs`
//! (`one_over_z_is_not_defensive`) pins the mechanism exactly. Run with
//! `--nocapture` for the table that `docs/lighting.md` quotes.
//!
//! These are fixed-seed measurements, not statistical tests: each
//! assertion holds a claim of the docs with a margin of several times
//! (measured values in each doc comment).

use ris::batch::Moments;
use ris::reuse::ReuseWeights;
use ris_cli::lighting::{Frames, Image, Method, Reuse, Scene, Visibility, luminance};

/// The case: 16×16, 16 moving spherical lights of radius 0.25
/// over 4 frames, spatiotemporal reuse with `ris render`'s defaults
/// (M = 32, 5 neighbours within 10 pixels, cap 20).
const SIZE: usize = 16;

fn method(weights: ReuseWeights) -> Method {
    Method::Reuse(Reuse {
        candidates: 32,
        neighbours: 5,
        radius: 10.0,
        cap: 20,
        weights,
        temporal: true,
        visibility: Visibility::Off,
        boiling: None,
        permutation: false,
        presample: None,
    })
}

const FRAMES: Frames = Frames {
    count: 4,
    motion: true,
};

/// Each pixel's luminance over one chain per render, for `renders`
/// independent renders (seeds 1000…), and each pixel's largest value.
fn one_chain(scene: &Scene, weights: ReuseWeights, renders: u64) -> (Vec<Moments>, Vec<f64>) {
    let mut pixels = vec![Moments::new(); SIZE * SIZE];
    let mut largest = vec![0.0f64; SIZE * SIZE];
    for seed in 1000..1000 + renders {
        let image = scene.render_frames(method(weights), (SIZE, SIZE), 1, FRAMES, seed, &|_, _| {});
        for ((m, top), px) in pixels.iter_mut().zip(&mut largest).zip(&image.pixels) {
            let l = luminance(*px);
            m.add(l);
            *top = top.max(l);
        }
    }
    (pixels, largest)
}

/// The MSE of one render of `spp` chains (seed 1) against `exact`.
fn mse(scene: &Scene, weights: ReuseWeights, spp: usize, exact: &Image) -> f64 {
    let image = scene.render_frames(method(weights), (SIZE, SIZE), spp, FRAMES, 1, &|_, _| {});
    image.mse(exact)
}

/// 1/Z against pairwise MIS, one chain per pixel over 2000 independent
/// renders: 1/Z's per-pixel variance, averaged over the image, is more
/// than 10 times pairwise's (measured 34×: 146 against 4.35); a handful
/// of pixels carry it (the 5 largest of 256 carry more than half,
/// measured 68%); and the largest single chain among those 5 pixels
/// exceeds 100 times its pixel's truth (measured 424× at pixel (10, 14),
/// whose mean of 2000 chains that one chain lifts from 12.5 to 14.3),
/// while pairwise's stays below 100× (measured 34×). A few rare chains
/// carry the error, so an image's MSE at one seed depends on whether its
/// N chains drew one: 1/Z's need not fall with N (printed at seed 1; at
/// seed 3, issue 25's case, `ris render` gives 0.26, 1.80 and 0.125 at
/// 32, 128 and 512 spp), pairwise's falls at every seed of
/// `docs/runs/z-tails.txt`.
#[test]
fn one_over_z_has_heavy_tails_where_pairwise_has_none() {
    let scene = Scene::new(16, 1).with_light_radius(0.25);
    let exact = scene.at_frame(3).reference(SIZE, SIZE);
    let renders = 2000;
    let mut mean_variance = Vec::new();
    for weights in [ReuseWeights::Z, ReuseWeights::Pairwise] {
        let (pixels, largest) = one_chain(&scene, weights, renders);
        let mut variance: Vec<(f64, usize)> = (pixels.iter().enumerate())
            .map(|(p, m)| (m.sample_variance().expect("renders"), p))
            .collect();
        let total: f64 = variance.iter().map(|v| v.0).sum();
        variance.sort_by(|a, b| b.0.total_cmp(&a.0));
        let top5: f64 = variance[..5].iter().map(|v| v.0).sum::<f64>() / total;
        let mean = total / (SIZE * SIZE) as f64;
        mean_variance.push(mean);
        println!(
            "{}: one chain's variance per pixel, mean {mean:.4e}; the largest pixel carries {:.3} of the sum, the 5 largest {top5:.3}",
            weights.name(),
            variance[0].0 / total
        );
        let mut tail = 0.0f64;
        for &(v, p) in &variance[..5] {
            let truth = luminance(exact.pixels[p]);
            tail = tail.max(largest[p] / truth);
            println!(
                "  pixel ({}, {}): truth {truth:.3}, mean {:.3}, variance {v:.4e}, largest chain {:.4e} = {:.0}x the truth",
                p % SIZE,
                p / SIZE,
                pixels[p].mean(),
                largest[p],
                largest[p] / truth
            );
        }
        let spp = [32, 128, 512];
        let mses: Vec<String> = (spp.iter())
            .map(|&n| format!("{n} spp {:.4e}", mse(&scene, weights, n, &exact)))
            .collect();
        println!("  MSE of one render (seed 1): {}", mses.join(", "));
        match weights {
            ReuseWeights::Z => {
                assert!(top5 > 0.5, "z: the 5 largest pixels carry {top5}");
                assert!(tail > 100.0, "z: the largest chain is {tail}x the truth");
            }
            _ => assert!(
                tail < 100.0,
                "pairwise: the largest chain is {tail}x the truth"
            ),
        }
    }
    let ratio = mean_variance[0] / mean_variance[1];
    println!("1/Z's mean per-pixel variance is {ratio:.1}x pairwise's");
    assert!(ratio > 10.0, "1/Z's variance is {ratio}x pairwise's only");
}
