//! The seven orthographic views of the pictures and EXR maps, and the camera that fits a surface
//! into a raster.
//!
//! World axes: +Y is up. `front` looks from +Z towards −Z, `back` from −Z, `right` from +X, `left`
//! from −X, `top` from +Y down (image up = −Z), `bottom` from −Y up (image up = +Z), `iso` from the
//! (1, 1, 1) direction with +Y up. Pixel `(x, y)` has its centre at `(x + 0.5, y + 0.5)`; `y` grows
//! downwards.

use glam::DVec3;

/// One orthographic view direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum View {
    Front,
    Back,
    Left,
    Right,
    Top,
    Bottom,
    Iso,
}

impl View {
    /// Every view, in the order the EXR parts are written.
    pub const ALL: [View; 7] = [
        View::Front,
        View::Back,
        View::Left,
        View::Right,
        View::Top,
        View::Bottom,
        View::Iso,
    ];

    /// The six axis views.
    pub const AXES: [View; 6] = [
        View::Front,
        View::Back,
        View::Left,
        View::Right,
        View::Top,
        View::Bottom,
    ];

    /// The view's name: the EXR part name and the picture suffix.
    pub fn name(self) -> &'static str {
        match self {
            View::Front => "front",
            View::Back => "back",
            View::Left => "left",
            View::Right => "right",
            View::Top => "top",
            View::Bottom => "bottom",
            View::Iso => "iso",
        }
    }

    /// (right, up, forward): an orthonormal right-handed image frame, `forward` pointing from the
    /// camera into the scene.
    pub fn frame(self) -> (DVec3, DVec3, DVec3) {
        let (forward, up) = match self {
            View::Front => (DVec3::NEG_Z, DVec3::Y),
            View::Back => (DVec3::Z, DVec3::Y),
            View::Right => (DVec3::NEG_X, DVec3::Y),
            View::Left => (DVec3::X, DVec3::Y),
            View::Top => (DVec3::NEG_Y, DVec3::NEG_Z),
            View::Bottom => (DVec3::Y, DVec3::Z),
            View::Iso => (-DVec3::ONE.normalize(), DVec3::Y),
        };
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        (right, up, forward)
    }
}

/// An orthographic camera fitted to a bounding box: world point → (pixel x, pixel y, depth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub view: View,
    pub width: usize,
    pub height: usize,
    right: DVec3,
    up: DVec3,
    forward: DVec3,
    /// Image-plane coordinates (along right, up) of the top-left corner, and the near depth.
    origin: (f64, f64, f64),
    /// Pixels per world unit.
    scale: f64,
}

impl Camera {
    /// Fits the box `[lo, hi]` seen from `view` into an image whose long side is `long_side` pixels,
    /// with a 3% margin on every side. A degenerate box gives a 1-unit square around it.
    pub fn fit(view: View, lo: DVec3, hi: DVec3, long_side: usize) -> Self {
        let (right, up, forward) = view.frame();
        let long_side = long_side.max(1);
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for i in 0..8 {
            let p = DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            for (k, axis) in [right, up, forward].into_iter().enumerate() {
                min[k] = min[k].min(p.dot(axis));
                max[k] = max[k].max(p.dot(axis));
            }
        }
        let mut extent = (max[0] - min[0]).max(max[1] - min[1]);
        if !(extent.is_finite() && extent > 0.0) {
            extent = 1.0;
        }
        let margin = 0.03 * extent;
        let (w, h) = (
            max[0] - min[0] + 2.0 * margin,
            max[1] - min[1] + 2.0 * margin,
        );
        let scale = long_side as f64 / w.max(h).max(f64::MIN_POSITIVE);
        let width = ((w * scale).round() as usize).clamp(1, long_side);
        let height = ((h * scale).round() as usize).clamp(1, long_side);
        // Centre the content in the rounded raster.
        let cx = 0.5 * (min[0] + max[0]) - 0.5 * width as f64 / scale;
        let cy = 0.5 * (min[1] + max[1]) + 0.5 * height as f64 / scale;
        Self {
            view,
            width,
            height,
            right,
            up,
            forward,
            origin: (cx, cy, min[2]),
            scale,
        }
    }

    /// (x, y) in pixels and depth (world units in front of the nearest box point; larger is farther).
    pub fn project(&self, p: DVec3) -> DVec3 {
        DVec3::new(
            (p.dot(self.right) - self.origin.0) * self.scale,
            (self.origin.1 - p.dot(self.up)) * self.scale,
            p.dot(self.forward) - self.origin.2,
        )
    }

    /// The viewing direction, from the camera into the scene.
    pub fn forward(&self) -> DVec3 {
        self.forward
    }

    /// Pixels per world unit.
    pub fn scale(&self) -> f64 {
        self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_orthonormal_and_right_handed() {
        for view in View::ALL {
            let (r, u, f) = view.frame();
            assert!((r.cross(u) - (-f)).length() < 1e-12, "{view:?}");
            assert!((r.length() - 1.0).abs() < 1e-12 && (u.length() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn the_box_fits_inside_the_raster() {
        let (lo, hi) = (DVec3::new(-1.0, 0.0, 2.0), DVec3::new(3.0, 1.0, 2.5));
        for view in View::ALL {
            let camera = Camera::fit(view, lo, hi, 256);
            assert_eq!(camera.width.max(camera.height), 256);
            for i in 0..8 {
                let p = DVec3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                );
                let q = camera.project(p);
                assert!(q.x > 0.0 && q.x < camera.width as f64, "{view:?} {q}");
                assert!(q.y > 0.0 && q.y < camera.height as f64, "{view:?} {q}");
                assert!(q.z >= -1e-12);
            }
        }
    }
}
