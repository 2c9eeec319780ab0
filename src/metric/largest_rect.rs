//! PLACEHOLDER until the real kernel lands: coordinate-ascent rectangle growth.
use glam::DVec2;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment2 {
    pub a: DVec2,
    pub b: DVec2,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedRect {
    pub center: DVec2,
    pub axis: DVec2,
    pub half: DVec2,
}

impl OrientedRect {
    pub fn area(&self) -> f64 {
        4.0 * self.half.x * self.half.y
    }
    pub fn local(&self, p: DVec2) -> DVec2 {
        let d = p - self.center;
        DVec2::new(
            d.dot(self.axis) / self.half.x,
            d.dot(self.axis.perp()) / self.half.y,
        )
    }
    pub fn contains(&self, p: DVec2, tol: f64) -> bool {
        let l = self.local(p);
        l.x.abs() <= 1.0 + tol && l.y.abs() <= 1.0 + tol
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectSearch {
    pub coarse_directions: usize,
}

impl Default for RectSearch {
    fn default() -> Self {
        RectSearch {
            coarse_directions: 16,
        }
    }
}

fn blocked(segs: &[(DVec2, DVec2)], lo: DVec2, hi: DVec2) -> bool {
    segs.iter().any(|&(a, b)| {
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let d = b - a;
        for (p, q) in [
            (-d.x, a.x - lo.x),
            (d.x, hi.x - a.x),
            (-d.y, a.y - lo.y),
            (d.y, hi.y - a.y),
        ] {
            if p == 0.0 {
                if q <= 0.0 {
                    return false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        t1 - t0 > 1e-12
    })
}

pub fn largest_rect_at(segments: &[Segment2], q: DVec2, theta: f64) -> Option<OrientedRect> {
    let axis = DVec2::new(theta.cos(), theta.sin());
    let rot = |p: DVec2| DVec2::new((p - q).dot(axis), (p - q).dot(axis.perp()));
    let segs: Vec<(DVec2, DVec2)> = segments.iter().map(|s| (rot(s.a), rot(s.b))).collect();
    let scale = segs.iter().fold(0.0f64, |m, s| {
        m.max(s.0.abs().max_element()).max(s.1.abs().max_element())
    });
    if scale == 0.0 {
        return None;
    }
    let mut lo = DVec2::splat(-scale * 1e-9);
    let mut hi = DVec2::splat(scale * 1e-9);
    if blocked(&segs, lo, hi) {
        return None;
    }
    for _ in 0..3 {
        for side in 0..4 {
            let (mut good, mut bad) = (0.0, 2.0 * scale);
            for _ in 0..40 {
                let mid = 0.5 * (good + bad);
                let (mut l, mut h) = (lo, hi);
                match side {
                    0 => l.x = -mid,
                    1 => h.x = mid,
                    2 => l.y = -mid,
                    _ => h.y = mid,
                }
                if blocked(&segs, l, h) {
                    bad = mid
                } else {
                    good = mid
                }
            }
            match side {
                0 => lo.x = lo.x.min(-good),
                1 => hi.x = hi.x.max(good),
                2 => lo.y = lo.y.min(-good),
                _ => hi.y = hi.y.max(good),
            }
        }
    }
    let c = 0.5 * (lo + hi);
    Some(OrientedRect {
        center: q + axis * c.x + axis.perp() * c.y,
        axis,
        half: 0.5 * (hi - lo),
    })
}

pub fn largest_rect(segments: &[Segment2], q: DVec2, params: &RectSearch) -> Option<OrientedRect> {
    (0..params.coarse_directions)
        .filter_map(|i| {
            largest_rect_at(
                segments,
                q,
                i as f64 * std::f64::consts::FRAC_PI_2 / params.coarse_directions as f64,
            )
        })
        .fold(None, |best: Option<OrientedRect>, r| match best {
            Some(b) if b.area() >= r.area() => Some(b),
            _ => Some(r),
        })
}
