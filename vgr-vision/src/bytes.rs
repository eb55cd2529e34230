//! Byte scans 16 bytes at a time, shared by the labelling and the windowed
//! hole filling.

/// 16 bytes as one word, so empty stretches are skipped 16 pixels at a time
/// (a byte-wise scan was most of `fill_holes`' time on a 640×480 frame).
pub(crate) fn word(chunk: &[u8]) -> u128 {
    let mut bytes = [0u8; 16];
    bytes.copy_from_slice(chunk);
    u128::from_le_bytes(bytes)
}

/// Index of the first byte that has a bit of `mask` set, scanning 16 bytes
/// at a time.
#[inline]
pub(crate) fn first_byte_with(bytes: &[u8], mask: u8) -> Option<usize> {
    let wide = u128::from_le_bytes([mask; 16]);
    let mut chunks = bytes.chunks_exact(16);
    let mut offset = 0;
    for chunk in &mut chunks {
        let hits = word(chunk) & wide;
        if hits != 0 {
            return Some(offset + hits.trailing_zeros() as usize / 8);
        }
        offset += 16;
    }
    chunks
        .remainder()
        .iter()
        .position(|&b| b & mask != 0)
        .map(|i| offset + i)
}
