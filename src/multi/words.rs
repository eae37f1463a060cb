//! Scripted random words for the unit tests of the multi-draw modules.

use core::convert::Infallible;
use rand::TryRng;

/// Returns scripted words, then `u64::MAX` forever.
pub(super) struct Words(pub(super) Vec<u64>);

impl TryRng for Words {
    type Error = Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        self.try_next_u64().map(|w| w as u32)
    }
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(if self.0.is_empty() {
            u64::MAX
        } else {
            self.0.remove(0)
        })
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        dst.fill(0xff);
        Ok(())
    }
}
