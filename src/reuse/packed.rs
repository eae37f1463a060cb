//! Finished reservoirs as plain old data, for GPU-style buffers.

use super::Finished;

macro_rules! packed {
    ($name:ident, $float:ty, $bytes:literal) => {
        #[doc = concat!(
            "A finished reservoir of a `u32` sample in `", stringify!($float),
            "`, as plain old data: ", $bytes, " bytes, no padding, every bit pattern allowed."
        )]
        ///
        /// A renderer keeps one per pixel in a buffer that it copies to a
        /// GPU or a file as bytes (with the `bytemuck` feature it is
        /// `bytemuck::Pod` and `Zeroable`), as RTXDI packs its reservoirs.
        /// Packing a [`Finished`] copies its fields; unpacking applies the
        /// library's one policy for bad values, as RTXDI's unpacking does: a
        /// W or p̂ that is NaN, negative or infinite, or a W without a p̂,
        /// unpacks as an empty reservoir of the same confidence. The zeroed
        /// value is the empty reservoir of confidence 0 with stand-in 0.
        ///
        /// # Algorithm
        ///
        /// The layout of [`Finished`]: W, p̂(y), M, then y (Bitterli et al.
        /// 2020's reservoir, with the target at the sample as RTXDI keeps
        /// it).
        ///
        /// # Performance
        ///
        /// Packing is a copy; unpacking adds two validity checks. No random
        /// numbers.
        ///
        /// # Example
        ///
        /// ```
        #[doc = concat!("use ris::reuse::{Finished, ", stringify!($name), "};")]
        ///
        #[doc = concat!("let f = Finished::<u32, ", stringify!($float), ">::new(7, 0.5, 2.0, 32);")]
        #[doc = concat!("let packed = ", stringify!($name), "::from(f);")]
        #[doc = concat!("assert_eq!(size_of_val(&packed), ", $bytes, ");")]
        #[doc = concat!("assert_eq!(Finished::<u32, ", stringify!($float), ">::from(packed), f);")]
        /// // A NaN W unpacks as an empty reservoir of the same confidence.
        #[doc = concat!("let bad = ", stringify!($name), " { contribution_weight: ", stringify!($float), "::NAN, ..packed };")]
        #[doc = concat!("let unpacked = Finished::<u32, ", stringify!($float), ">::from(bad);")]
        /// assert_eq!((unpacked.sample(), unpacked.confidence()), (None, 32));
        /// ```
        #[derive(Debug, Clone, Copy, PartialEq, Default)]
        #[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
        #[repr(C)]
        pub struct $name {
            /// W; 0 for an empty reservoir.
            pub contribution_weight: $float,
            /// p̂(y); 0 for an empty reservoir.
            pub target: $float,
            /// M, the candidates the reservoir stands for.
            pub confidence: u32,
            /// y, or the stand-in of an empty reservoir.
            pub sample: u32,
        }

        impl From<Finished<u32, $float>> for $name {
            fn from(f: Finished<u32, $float>) -> Self {
                let (contribution_weight, target, confidence, sample) = f.into_parts();
                $name {
                    contribution_weight,
                    target,
                    confidence,
                    sample,
                }
            }
        }

        impl From<$name> for Finished<u32, $float> {
            fn from(p: $name) -> Self {
                Finished::new(p.sample, p.contribution_weight, p.target, p.confidence)
            }
        }
    };
}

packed!(Packed32, f32, "16");
packed!(Packed64, f64, "24");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_reservoirs_take_16_and_24_bytes_and_round_trip() {
        assert_eq!(size_of::<Packed32>(), 16);
        assert_eq!(size_of::<Packed64>(), 24);
        let f = Finished::<u32, f32>::new(9, 0.25, 3.0, 40);
        assert_eq!(Finished::from(Packed32::from(f)), f);
        let g = Finished::<u32, f64>::new(9, 1e-300, 1e300, u32::MAX);
        assert_eq!(Finished::from(Packed64::from(g)), g);
        // The stand-in of an empty reservoir is kept as it is.
        let e = Finished::<u32, f32>::empty(u32::MAX, 5);
        assert_eq!(Packed32::from(e).sample, u32::MAX);
        assert_eq!(Packed32::default(), Packed32::from(Finished::empty(0, 0)));
    }

    #[test]
    fn bad_values_unpack_as_empty_of_the_same_confidence() {
        let good = Packed32::from(Finished::<u32, f32>::new(3, 2.0, 0.5, 12));
        for bad in [
            Packed32 {
                contribution_weight: f32::NAN,
                ..good
            },
            Packed32 {
                contribution_weight: -1.0,
                ..good
            },
            Packed32 {
                target: f32::INFINITY,
                ..good
            },
            Packed32 {
                target: 0.0,
                ..good
            },
            Packed32 {
                contribution_weight: 0.0,
                ..good
            },
        ] {
            let f = Finished::<u32, f32>::from(bad);
            assert_eq!((f.sample(), f.confidence()), (None, 12), "{bad:?}");
        }
    }

    #[cfg(feature = "bytemuck")]
    #[test]
    fn a_buffer_of_packed_reservoirs_is_its_bytes() {
        let buffer: Vec<Packed32> = (0..4u32)
            .map(|i| Finished::<u32, f32>::new(i, 0.5, 1.0 + i as f32, 8).into())
            .collect();
        let bytes: &[u8] = bytemuck::cast_slice(&buffer);
        assert_eq!(bytes.len(), 64);
        assert_eq!(bytemuck::cast_slice::<u8, Packed32>(bytes), &buffer[..]);
        let zeroed: Packed64 = bytemuck::Zeroable::zeroed();
        assert!(Finished::<u32, f64>::from(zeroed).is_empty());
    }
}
