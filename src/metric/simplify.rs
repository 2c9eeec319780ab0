//! PLACEHOLDER until the real kernel lands.
use glam::DVec2;
pub fn simplify_loop(points: &[DVec2], _q: DVec2, _tolerance: f64) -> Vec<DVec2> {
    points.to_vec()
}
