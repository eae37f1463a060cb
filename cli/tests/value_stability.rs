//! Value stability of the demo's reuse renders: the exact bits of seeded
//! images, as `tests/value_stability.rs` pins the library's.
//!
//! A change to any value below changes what every seeded reuse render
//! draws or weighs; a change that means to keep the values (a faster
//! combination, a faster neighbour draw) must keep these. The pins are
//! those of 1bdc838, before the lean combination of issue 25, on Linux
//! x86-64 with glibc's libm (the lights' motion and the fallback of the
//! neighbour draw call its `sin` and `cos`).

use ris::reuse::ReuseWeights;
use ris_cli::lighting::{Frames, Method, Reuse, Scene, Visibility};

/// FNV-1a over the bits of every pixel's three channels.
fn hash(pixels: &[[f64; 3]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for c in pixels.iter().flatten() {
        h = (h ^ c.to_bits()).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// 48 reuse renders (24×24, 4 frames of moving lights, one chain; 1 000
/// point lights and 16 spherical ones of radius 0.2; the four weightings;
/// visibility off, biased and unbiased; seeds 1 and 2, seed 2 with
/// permutation sampling) give the pinned image bits, shadow rays and
/// target evaluations.
#[test]
fn reuse_renders_keep_their_bits() {
    let mut values = Vec::new();
    for (lights, radius) in [(1000, 0.0), (16, 0.2)] {
        for weights in ReuseWeights::ALL {
            for visibility in [Visibility::Off, Visibility::Biased, Visibility::Unbiased] {
                for seed in [1, 2] {
                    let scene = match radius > 0.0 {
                        true => Scene::new(lights, seed).with_light_radius(radius),
                        false => Scene::new(lights, seed),
                    };
                    let reuse = Reuse {
                        candidates: 8,
                        neighbours: 5,
                        radius: 10.0,
                        cap: 20,
                        weights,
                        temporal: true,
                        visibility,
                        boiling: None,
                        permutation: seed == 2,
                        presample: None,
                    };
                    let frames = Frames {
                        count: 4,
                        motion: true,
                    };
                    let method = Method::Reuse(reuse);
                    let image = scene.render_frames(method, (24, 24), 1, frames, seed, &|_, _| {});
                    values.push((
                        hash(&image.pixels),
                        image.shadow_rays,
                        image.target_evaluations,
                    ));
                }
            }
        }
    }
    assert_eq!(values, PINNED);
}

/// Point lights, then spherical; constant, z, balance, pairwise; off,
/// biased, unbiased; seeds 1 and 2.
const PINNED: [(u64, u64, u64); 48] = [
    (0x6ebec58c1fa8b68c, 576, 31670),
    (0x030dcc0d12ec2286, 576, 31645),
    (0x65fc16c84b41e4a8, 1152, 30938),
    (0x6efa3f88704b8b35, 1152, 30557),
    (0x65fc16c84b41e4a8, 1152, 30938),
    (0x6efa3f88704b8b35, 1152, 30557),
    (0x5214d15db83dee89, 576, 44910),
    (0x87bb1d9b5d39e5a6, 576, 44874),
    (0xaa7b57a4df792363, 1152, 44119),
    (0x70872cbc9879f670, 1152, 43786),
    (0xe02f1e15c66603d4, 4470, 44136),
    (0xb9c4311876838d7b, 4458, 43805),
    (0x4d43a456f8bdb070, 576, 90930),
    (0xc23e96e4bed6f172, 576, 90731),
    (0xcd19ee1e947265d9, 1152, 87155),
    (0x718cc5a11374f4ba, 1152, 84536),
    (0x028d00a2c4339a58, 14627, 85343),
    (0x5b31826975eaa591, 13991, 82370),
    (0x017c12378b7e8f07, 576, 44908),
    (0x3a3fa415a2f1dbd0, 576, 44849),
    (0x4c116aa412b7e103, 1152, 43521),
    (0xe9c8891b4d66e2ec, 1152, 42460),
    (0x536e0ae816bad4fc, 4251, 42770),
    (0x1803f57fe7783b09, 4156, 41977),
    (0xae4cc8d33b91d979, 561, 30622),
    (0x0b0cb21d8fca4e8d, 555, 30263),
    (0xde3d663d5596bed7, 1121, 29663),
    (0x7b84e7d560295c7b, 1110, 29574),
    (0xde3d663d5596bed7, 1121, 29663),
    (0x7b84e7d560295c7b, 1110, 29574),
    (0x6788cb5db80f2774, 561, 43319),
    (0xea717bef41ad2180, 555, 42644),
    (0x705a018aedd8e2a7, 1122, 42407),
    (0xde5b5e0a38c3d641, 1110, 41788),
    (0x4b80ed223e5c8ff7, 3982, 42367),
    (0x529cf84a2335f40a, 3795, 41737),
    (0xc9044ee264fb92b8, 561, 85953),
    (0xa7db85090d8e60bc, 555, 84893),
    (0x2652f948f7d44a43, 1121, 81465),
    (0xc34f7ea4478ed8fc, 1110, 80397),
    (0xac43e78cc48823df, 11103, 79573),
    (0x5cef6a3aabd94f13, 10480, 78844),
    (0x4543b26bd03d614a, 561, 43272),
    (0x755a551801bd831a, 556, 42664),
    (0x9e2f5c56e3fa2de7, 1122, 41601),
    (0x2aefc006631fc100, 1109, 41124),
    (0xbef5b5d1432fb416, 3678, 40948),
    (0x08f126478a808da3, 3525, 40864),
];
