//! Counterpart of `shaders/scan.comp`: the exclusive prefix sums the counting pass's
//! counts become, and the sizes of the scan's levels (planned in
//! [`crate::packing::adaptive::scan_level_sizes`]).

/// The exclusive prefix sums of `values` (wrapping at 2³², as the kernel adds): the CPU
/// counterpart of `shaders/scan.comp`.
pub fn exclusive_scan_cpu(values: &[u32]) -> Vec<u32> {
    values
        .iter()
        .scan(0u32, |acc, &v| {
            let first = *acc;
            *acc = acc.wrapping_add(v);
            Some(first)
        })
        .collect()
}
