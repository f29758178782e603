//! What the benches share.

/// The median of `v` (the mean of the two middle values for an even count), NaN sorted last
/// (`f64::total_cmp`) rather than a panic; NaN for an empty `v`.
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len().is_multiple_of(2) {
        0.5 * (v[m - 1] + v[m])
    } else {
        v[m]
    }
}
