//! Per-direction kernel: the query-point staircase on segments with exact ramps
//! (algorithm.md §2.3 and §2.3b; the paper's extension of Orlowski's algorithm [18] to rectangles
//! constrained to contain the query point).
//!
//! Everything here works in the *rotated frame*: coordinates relative to the query point q, rotated
//! by −θ, so that the rectangle is `[x0, x1] × [y0, y1]` with `x0 ≤ 0 ≤ x1` and `y0 ≤ 0 ≤ y1`, and its
//! interior is the open box.
//!
//! # Reduction to four quadrant envelopes
//! 1. A segment crossing the vertical axis strictly (points on both sides of `x = 0`) at height
//!    `c > 0` forces `y1 ≤ c`, because its points just beside `(0, c)` would otherwise lie inside;
//!    likewise below and on the horizontal axis. A segment that only touches the axis (an end on
//!    it) bounds the extent at that end in the same way, conservatively. This gives the extents `Y_bot < 0 < Y_top`,
//!    `X_left < 0 < X_right`; if one is missing q is not enclosed in that direction (unbounded).
//! 2. Every segment is split where it crosses an axis. A piece then lies (weakly) on one side of
//!    each axis, so it belongs to one quadrant (up/down × left/right); pieces on an axis are put in
//!    both neighbouring quadrants, which is conservative. Only the parts inside the box
//!    `[X_left, X_right] × [Y_bot, Y_top]` matter.
//! 3. In a quadrant use the distance `h ≥ 0` from the horizontal axis and the mirrored abscissa
//!    `g ≤ 0` (`g = x` on the left, `g = −x` on the right). A piece spanning `h ∈ [lo, hi]` meets the
//!    open rectangle iff the rectangle reaches beyond `lo` (`y1 > lo` up, `−y0 > lo` down) and its
//!    side passes inside the piece, so the rectangle must satisfy `side ≥ max g over the piece's part
//!    with h < reach`. The quadrant constraint is therefore the *running maximum*
//!    `F(h) = max(base, sup{ g(p) : p in a piece, h(p) < h })`, a nondecreasing, piecewise-linear,
//!    left-continuous function: receding pieces contribute exact steps, approaching pieces exact
//!    ramps (no subdivision, §2.3b).
//! 4. The rectangle reaching `y` up and `t = −y0` down is then
//!    `x0 = max(F_ul(y), F_dl(t))`, `x1 = min(−F_ur(y), −F_dr(t))`, and we maximise
//!    `Φ(y, t) = (y + t)·(x1 − x0)`.
//!
//! # Exact maximisation (§2.3b)
//! Merging the two up envelopes gives *bands* in `y` on which both are linear; likewise in `t`.
//! On a box (band × band) `Φ = s·w` with `s = y + t` and `w = min(R_u, R_d) − max(L_u, L_d)`. On each
//! region where the min and max do not switch, `Φ` is a quadratic with Hessian determinant
//! `−(B − C)² ≤ 0` (a saddle, or a function of `s` alone), so its maximum lies on the region's
//! boundary: the box edges or the two *ridges* `R_u = R_d`, `L_u = L_d`, which are straight lines in
//! the box. On each of those lines `Φ` is a piecewise quadratic in one parameter with at most three
//! regimes, maximised in closed form. The near edges of a box (`y = y_a`, `t = t_a`) are dominated
//! by the far edges of the preceding boxes, where the envelopes take their left-continuous, looser
//! values, so only the far edges and the ridges are examined. The pairs are pruned as in §2.3
//! step 5: widths only shrink along both band lists.

use glam::DVec2;

use super::Segment2;

/// Relative length below which an approaching piece is treated as a step at its highest value
/// (conservative): its ramp slope would not be representable.
const RAMP_MIN_SPAN: f64 = 1e-12;

/// An obstacle piece in one quadrant: `h ∈ [lo, hi]`, with mirrored abscissa `g_lo` at `lo` and
/// `g_hi` at `hi` (both `≤ 0`). For a piece at constant `h`, `g_lo = g_hi` = its largest `g`.
#[derive(Clone, Copy, Debug)]
struct Piece {
    lo: f64,
    hi: f64,
    g_lo: f64,
    g_hi: f64,
}

/// An approaching piece seen as the ramp `g(h) = g_lo + slope·(h − lo)` for `h ∈ [lo, hi]`.
#[derive(Clone, Copy, Debug)]
struct Ramp {
    lo: f64,
    hi: f64,
    g_lo: f64,
    slope: f64,
}

impl Ramp {
    fn at(&self, h: f64) -> f64 {
        self.g_lo + self.slope * (h - self.lo)
    }
}

/// One linear part of a quadrant envelope on the half-open interval `(h0, h1]`, `h0 < h1`:
/// `F(h) = v0 + slope·(h − h0)`, `v0` being the right limit at `h0`.
#[derive(Clone, Copy, Debug)]
struct Lin {
    h0: f64,
    h1: f64,
    v0: f64,
    slope: f64,
}

impl Lin {
    fn at(&self, h: f64) -> f64 {
        self.v0 + self.slope * (h.clamp(self.h0, self.h1) - self.h0)
    }
}

/// A band `[h0, h1]` of one half (up or down) on which the left bound `L(h) = l0 + ls·(h − h0)` and
/// the right bound `R(h) = r0 + rs·(h − h0)` are both linear. `l0`, `r0` are right limits at `h0`.
#[derive(Clone, Copy, Debug)]
struct Band {
    h0: f64,
    h1: f64,
    l0: f64,
    ls: f64,
    r0: f64,
    rs: f64,
}

impl Band {
    fn left(&self, h: f64) -> f64 {
        self.l0 + self.ls * (h - self.h0)
    }
    fn right(&self, h: f64) -> f64 {
        self.r0 + self.rs * (h - self.h0)
    }
}

/// A segment `a b` in the rotated frame, with whether it strictly crosses the vertical axis
/// (`x = 0`) and the horizontal one.
#[derive(Clone, Copy, Debug)]
struct Rotated {
    a: DVec2,
    b: DVec2,
    crosses: [bool; 2],
}

/// The best rectangle found in the rotated frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Solution {
    pub area: f64,
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

/// Reusable buffers for [`best_at`], so that an orientation search allocates once.
#[derive(Debug)]
pub(crate) struct Workspace {
    /// The segments in the rotated frame, with their axis crossings.
    rotated: Vec<Rotated>,
    /// Quadrants: up-left, up-right, down-left, down-right.
    pieces: [Vec<Piece>; 4],
    envelopes: [Vec<Lin>; 4],
    ramps: Vec<Ramp>,
    up: Vec<Band>,
    down: Vec<Band>,
}

impl Workspace {
    /// Buffers sized for `n` segments, so that the first direction does not reallocate.
    pub(crate) fn new(n: usize) -> Self {
        let quadrant = n / 2 + 4;
        Self {
            rotated: Vec::with_capacity(n),
            pieces: std::array::from_fn(|_| Vec::with_capacity(quadrant)),
            envelopes: std::array::from_fn(|_| Vec::with_capacity(quadrant)),
            ramps: Vec::with_capacity(8),
            up: Vec::with_capacity(n + 4),
            down: Vec::with_capacity(n + 4),
        }
    }
}

/// Largest rectangle in the rotated frame given by `(cos θ, sin θ)` for the segments `rel`, already
/// relative to q. Returns `Some` iff the optimum is positive and `≥ at_least`; directions whose
/// axis-extent bound is below `at_least` are skipped after O(n) work (branch and bound, §2.3 step 2).
pub(crate) fn best_at(
    ws: &mut Workspace,
    rel: &[Segment2],
    cos: f64,
    sin: f64,
    at_least: f64,
) -> Option<Solution> {
    // Steps 1–2: rotate by −θ, note where each segment crosses an axis and find the axis extents.
    // The rotated segments are kept for step 3.
    ws.rotated.clear();
    let (mut y_top, mut y_bot) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut x_right, mut x_left) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in rel {
        let a = DVec2::new(cos * s.a.x + sin * s.a.y, cos * s.a.y - sin * s.a.x);
        let b = DVec2::new(cos * s.b.x + sin * s.b.y, cos * s.b.y - sin * s.b.x);
        let d = b - a;
        let meets = [meets(a.x, b.x), meets(a.y, b.y)];
        let through_q = match meets[0] {
            Meets::Apart => false,
            Meets::Crosses => {
                let y = a.y + d.y * crossing(a.x, b.x);
                !extend(y, y, &mut y_top, &mut y_bot)
            }
            Meets::Maybe => !touch(a.x, b.x, a.y, b.y, &mut y_top, &mut y_bot),
        } || match meets[1] {
            Meets::Apart => false,
            Meets::Crosses => {
                let x = a.x + d.x * crossing(a.y, b.y);
                !extend(x, x, &mut x_right, &mut x_left)
            }
            Meets::Maybe => !touch(a.y, b.y, a.x, b.x, &mut x_right, &mut x_left),
        };
        let crosses = meets.map(|m| m == Meets::Crosses);
        if through_q {
            return None; // no rectangle of positive area has q on both sides of the segment
        }
        ws.rotated.push(Rotated { a, b, crosses });
    }
    let bound = (y_top - y_bot) * (x_right - x_left);
    if !bound.is_finite() || bound < at_least {
        return None;
    }
    let bases = [x_left, -x_right, x_left, -x_right];
    let heights = [y_top, y_top, -y_bot, -y_bot];

    // Step 3: split every segment where it crosses an axis, so that each piece lies in one
    // quadrant, and keep the pieces that can constrain a rectangle in the extent box
    // (`Quadrants::add`). Pieces are not clipped to the box: parts beyond it are dominated by the
    // box itself (the envelopes start at its sides and stop at its top), which saves the clipping
    // divisions. Segments wholly beyond one side of the box (see [`beyond`]) are skipped.
    let mut quadrants = Quadrants {
        pieces: &mut ws.pieces,
        bases,
        heights,
    };
    quadrants.clear();
    for &Rotated { a, b, crosses } in &ws.rotated {
        if beyond(a, b, [x_left, x_right, y_bot, y_top]) {
            continue;
        }
        let d = b - a;
        let on_x = |t: f64| DVec2::new(0.0, a.y + d.y * t);
        let on_y = |t: f64| DVec2::new(a.x + d.x * t, 0.0);
        let tx = crosses[0].then(|| crossing(a.x, b.x));
        let ty = crosses[1].then(|| crossing(a.y, b.y));
        match (tx, ty) {
            (None, None) => quadrants.add(a, b),
            (Some(t), None) => {
                quadrants.add(a, on_x(t));
                quadrants.add(on_x(t), b);
            }
            (None, Some(t)) => {
                quadrants.add(a, on_y(t));
                quadrants.add(on_y(t), b);
            }
            (Some(tx), Some(ty)) => {
                let (m1, m2) = if tx <= ty {
                    (on_x(tx), on_y(ty))
                } else {
                    (on_y(ty), on_x(tx))
                };
                quadrants.add(a, m1);
                quadrants.add(m1, m2);
                quadrants.add(m2, b);
            }
        }
    }

    // Step 4: the running-maximum envelopes (exact steps and ramps), one half at a time. A half
    // bounds the area by `max (h1 + other half's height)·(width at the band start)`, which prunes
    // the direction before the other half is built.
    for (half, [left, right]) in [[0, 1], [2, 3]].into_iter().enumerate() {
        for k in [left, right] {
            // `lo ≥ 0`, so its bits order it as numbers (`+ 0.0` maps −0.0 to 0.0).
            ws.pieces[k].sort_unstable_by_key(|p| (p.lo + 0.0).to_bits());
            build_envelope(
                &ws.pieces[k],
                bases[k],
                heights[k],
                &mut ws.ramps,
                &mut ws.envelopes[k],
            );
        }
        let bands = if half == 0 { &mut ws.up } else { &mut ws.down };
        merge_bands(
            &ws.envelopes[left],
            &ws.envelopes[right],
            x_left,
            x_right,
            bands,
        );
        let other = heights[2 - 2 * half];
        let bound = bands
            .iter()
            .map(|b| (b.h1 + other) * (b.r0 - b.l0))
            .fold(0.0, f64::max);
        if bound < at_least {
            return None;
        }
    }

    // Step 5: pruned search over band pairs.
    maximise(&ws.up, &ws.down, at_least)
}

/// The parameter along a segment with end coordinates `u0`, `u1` at which it crosses `u = 0`.
fn crossing(u0: f64, u1: f64) -> f64 {
    u0 / (u0 - u1)
}

/// How a segment with end coordinates `u0`, `u1` meets the axis `u = 0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Meets {
    /// Both ends strictly on one side: the segment neither crosses nor touches the axis.
    Apart,
    /// Points strictly on both sides.
    Crosses,
    /// Neither of those (an end on the axis, an underflowing product, a NaN): [`touch`] decides.
    Maybe,
}

/// Classifies a segment against the axis `u = 0` by the sign of `u0·u1`, which decides whenever it
/// is not zero (a positive product has nonzero factors of one sign, a negative one of opposite
/// signs); a zero product (an end on the axis, or an underflow) falls back to the comparisons, and
/// a NaN one (an infinite end times zero, or a NaN end) never crosses.
#[inline]
fn meets(u0: f64, u1: f64) -> Meets {
    let product = u0 * u1;
    if product > 0.0 {
        Meets::Apart
    } else if product < 0.0
        || (product == 0.0 && ((u0 < 0.0 && u1 > 0.0) || (u0 > 0.0 && u1 < 0.0)))
    {
        Meets::Crosses
    } else {
        Meets::Maybe
    }
}

/// Whether the rotated segment `a b` lies wholly beyond one side of the box
/// `[x_left, x_right] × [y_bot, y_top]` (on the side or outside it). Then every piece it yields is
/// dropped by [`Quadrants::add`]: the piece's points are `a`, `b` and the segment's axis crossings,
/// and a crossing of the other axis is beyond the side too, because the extents are the nearest
/// crossings (e.g. a segment with `a.y, b.y ≥ y_top` crossing `x = 0` does so at a height
/// `≥ y_top`). Skipping it is therefore exact.
fn beyond(a: DVec2, b: DVec2, [x_left, x_right, y_bot, y_top]: [f64; 4]) -> bool {
    (a.y >= y_top && b.y >= y_top)
        || (a.y <= y_bot && b.y <= y_bot)
        || (a.x <= x_left && b.x <= x_left)
        || (a.x >= x_right && b.x >= x_right)
}

/// Tightens the extents along one axis with an obstacle spanning `[v_min, v_max]` on it: a strict
/// crossing (`v_min = v_max`), or a segment lying on the axis, which acts as a crossing at its end
/// nearest to q (conservative). Returns `false` when the obstacle contains q.
fn extend(v_min: f64, v_max: f64, pos: &mut f64, neg: &mut f64) -> bool {
    if v_min > 0.0 {
        *pos = pos.min(v_min);
    } else if v_max < 0.0 {
        *neg = neg.max(v_max);
    } else {
        return false;
    }
    true
}

/// Tightens the extents along one axis with a segment that does not cross it strictly but may
/// touch it: `u0`, `u1` are its end coordinates across the axis and `v0`, `v1` along it. An end on
/// the axis (`u = 0`) is a point of the segment that the open rectangle must not contain, so it
/// bounds the extent on its side like a crossing (conservative: only rectangles with q on a side
/// that the segment does not enter are lost); a segment lying on the axis bounds it at its end
/// nearest to q. (Missing the touching ends would leave q unenclosed in directions where a
/// boundary vertex lies exactly on an axis through q.) Returns `false` when the segment contains q.
fn touch(u0: f64, u1: f64, v0: f64, v1: f64, pos: &mut f64, neg: &mut f64) -> bool {
    match (u0 == 0.0, u1 == 0.0) {
        (true, true) => extend(v0.min(v1), v0.max(v1), pos, neg),
        (true, false) => extend(v0, v0, pos, neg),
        (false, true) => extend(v1, v1, pos, neg),
        (false, false) => true,
    }
}

/// The pieces of the four quadrants, with the extent box they are filed against.
struct Quadrants<'a> {
    pieces: &'a mut [Vec<Piece>; 4],
    /// Per quadrant, the mirrored abscissa of the box side (`X_left`, `−X_right`) ...
    bases: [f64; 4],
    /// ... and the distance of the box top or bottom from the horizontal axis.
    heights: [f64; 4],
}

impl Quadrants<'_> {
    fn clear(&mut self) {
        for p in self.pieces.iter_mut() {
            p.clear();
        }
    }

    /// Files the piece `p r` (which crosses no axis) into its quadrant, or into both neighbouring
    /// quadrants when it lies on an axis (conservative). A piece that cannot constrain a rectangle
    /// in the extent box (starting at or above its top, or lying beyond its side) is dropped, and a
    /// piece too short in `h` to carry a ramp becomes a step at its highest value (conservative).
    fn add(&mut self, p: DVec2, r: DVec2) {
        let (side, level) = (p.x + r.x, p.y + r.y);
        // Off both axes (the usual case) the piece has one quadrant; on an axis, or NaN (which
        // the comparisons below keep out of every quadrant), the general test decides.
        if level.abs() > 0.0 && side.abs() > 0.0 {
            // One copy of `file` per quadrant, so that its signs are constants.
            match (level > 0.0, side > 0.0) {
                (true, false) => self.file::<0>(p, r),
                (true, true) => self.file::<1>(p, r),
                (false, false) => self.file::<2>(p, r),
                (false, true) => self.file::<3>(p, r),
            }
            return;
        }
        let quadrants = [
            level >= 0.0 && side <= 0.0,
            level >= 0.0 && side >= 0.0,
            level <= 0.0 && side <= 0.0,
            level <= 0.0 && side >= 0.0,
        ];
        if quadrants[0] {
            self.file::<0>(p, r);
        }
        if quadrants[1] {
            self.file::<1>(p, r);
        }
        if quadrants[2] {
            self.file::<2>(p, r);
        }
        if quadrants[3] {
            self.file::<3>(p, r);
        }
    }

    /// Files the piece `p r` into quadrant `K` (see [`Quadrants::add`]).
    #[inline]
    fn file<const K: usize>(&mut self, p: DVec2, r: DVec2) {
        let (hs, gs) = (
            if K < 2 { 1.0 } else { -1.0 },
            if K.is_multiple_of(2) { 1.0 } else { -1.0 },
        );
        // Rounding may leave an end a hair across an axis: clamp into the quadrant.
        let (hp, gp) = ((hs * p.y).max(0.0), (gs * p.x).min(0.0));
        let (hr, gr) = ((hs * r.y).max(0.0), (gs * r.x).min(0.0));
        let (lo, mut g_lo, hi, mut g_hi) = if hp <= hr {
            (hp, gp, hr, gr)
        } else {
            (hr, gr, hp, gp)
        };
        let (base, height) = (self.bases[K], self.heights[K]);
        if lo >= height || g_lo.max(g_hi) <= base {
            return;
        }
        if g_hi > g_lo && hi - lo <= RAMP_MIN_SPAN * height {
            g_lo = g_hi;
        } else if hi <= lo {
            let g = g_lo.max(g_hi);
            (g_lo, g_hi) = (g, g);
        }
        self.pieces[K].push(Piece { lo, hi, g_lo, g_hi });
    }
}

/// Builds the running maximum `F(h) = max(base, sup{g : h(piece point) < h})` on `(0, height]` as a
/// list of [`Lin`] parts, by a sweep in `h` over the pieces sorted by `lo`.
///
/// The sweep follows the current trajectory of `F` (constant, or rising along a *driver* ramp) and
/// stops at the next event: a piece start (possible jump), the driver's end, or a steeper pending
/// ramp catching up with the trajectory. Requiring the catcher to be strictly steeper than the
/// trajectory makes every event either advance `h` or consume a piece or a pending ramp, so the
/// sweep terminates.
fn build_envelope(
    pieces: &[Piece],
    base: f64,
    height: f64,
    ramps: &mut Vec<Ramp>,
    out: &mut Vec<Lin>,
) {
    out.clear();
    ramps.clear();
    let mut h = 0.0;
    let mut v = base;
    let mut driver: Option<Ramp> = None;
    let mut next = 0;
    loop {
        let slope = driver.map_or(0.0, |d| d.slope);
        let mut e = height;
        if let Some(p) = pieces.get(next) {
            e = e.min(p.lo);
        }
        if let Some(d) = driver {
            e = e.min(d.hi);
        }
        let mut catcher = None;
        for (k, r) in ramps.iter().enumerate() {
            if r.slope > slope {
                let meet = ((v - slope * h) - (r.g_lo - r.slope * r.lo)) / (r.slope - slope);
                let meet = meet.max(h);
                if meet < e && meet < r.hi {
                    e = meet;
                    catcher = Some(k);
                }
            }
        }
        if e > h {
            out.push(Lin {
                h0: h,
                h1: e,
                v0: v,
                slope,
            });
            v = driver.map_or(v, |d| d.at(e).max(v));
            h = e;
        }
        if h >= height {
            break;
        }
        if let Some(k) = catcher {
            let r = ramps.swap_remove(k);
            if let Some(d) = driver.take().filter(|d| d.hi > h) {
                ramps.push(d);
            }
            v = v.max(r.at(h));
            driver = Some(r);
            continue;
        }
        if driver.is_some_and(|d| d.hi <= h) {
            driver = None;
        }
        while let Some(p) = pieces.get(next).filter(|p| p.lo <= h) {
            next += 1;
            let ramp = (p.g_hi > p.g_lo).then(|| Ramp {
                lo: p.lo,
                hi: p.hi,
                g_lo: p.g_lo,
                slope: (p.g_hi - p.g_lo) / (p.hi - p.lo),
            });
            if p.g_lo > v {
                v = p.g_lo;
                if let Some(d) = driver.take() {
                    ramps.push(d);
                }
                driver = ramp;
            } else if let Some(r) = ramp.filter(|_| p.g_hi > v) {
                ramps.push(r);
            }
        }
        // Pending ramps that ended or can no longer exceed F are dropped.
        ramps.retain(|r| r.hi > h && r.at(r.hi) > v);
    }
}

/// Merges a left and a right envelope of one half into bands where both are linear, after a
/// zero-length band at `h = 0` carrying only the extent box (the rectangle not reaching into this
/// half at all). Stops at the first band with no positive width: widths only shrink with `h`.
fn merge_bands(left: &[Lin], right: &[Lin], x_left: f64, x_right: f64, out: &mut Vec<Band>) {
    out.clear();
    out.push(Band {
        h0: 0.0,
        h1: 0.0,
        l0: x_left,
        ls: 0.0,
        r0: x_right,
        rs: 0.0,
    });
    let (mut i, mut j, mut h) = (0, 0, 0.0);
    while let (Some(l), Some(r)) = (left.get(i), right.get(j)) {
        let e = l.h1.min(r.h1);
        let (l0, r0) = (l.at(h), -r.at(h));
        if r0 - l0 <= 0.0 {
            break;
        }
        if e > h {
            out.push(Band {
                h0: h,
                h1: e,
                l0,
                ls: l.slope,
                r0,
                rs: -r.slope,
            });
            h = e;
        }
        if l.h1 <= e {
            i += 1;
        }
        if r.h1 <= e {
            j += 1;
        }
    }
}

/// Running best of the band-pair search; a candidate is accepted when it is positive and beats the
/// current best, or reaches `at_least` while nothing has been found yet.
struct Best {
    area: f64,
    found: Option<Solution>,
}

impl Best {
    fn offer(&mut self, up: &Band, down: &Band, y: f64, t: f64) {
        let y = y.clamp(up.h0, up.h1);
        let t = t.clamp(down.h0, down.h1);
        let x0 = up.left(y).max(down.left(t));
        let x1 = up.right(y).min(down.right(t));
        let area = (y + t) * (x1 - x0);
        let accept = if self.found.is_some() {
            area > self.area
        } else {
            area >= self.area
        };
        if area > 0.0 && accept {
            self.area = area;
            self.found = Some(Solution {
                area,
                x0,
                x1,
                y0: -t,
                y1: y,
            });
        }
    }
}

/// Pruned search over band pairs (§2.3 step 5), with two dominance rules that leave only the pairs
/// where the up and down constraints interleave (typically O(k_u + k_d) of them):
/// * if the down band after `d` is strictly looser than `u` at its start (`R_d > R_u`, `L_d < L_u`
///   there), the down constraints never bind in the box `u × d`, so `Φ = s·w_u(y)` grows with `t`
///   and the box is dominated by the next one, where `Φ` keeps growing from its near edge;
/// * symmetrically, if the up band after `u` is strictly looser than `d`, the box is dominated by the
///   box above, and so are all later `d` (tighter still).
fn maximise(up: &[Band], down: &[Band], at_least: f64) -> Option<Solution> {
    let t_max = down.last().map_or(0.0, |b| b.h1);
    let mut best = Best {
        area: at_least,
        found: None,
    };
    let mut looser = 0;
    for (i, u) in up.iter().enumerate() {
        let wu = u.r0 - u.l0;
        if wu <= 0.0 {
            break;
        }
        if (u.h1 + t_max) * wu < best.area {
            continue;
        }
        // The prefix of down bands looser than u only grows as u tightens: a forward pointer.
        while down.get(looser).is_some_and(|d| d.r0 > u.r0 && d.l0 < u.l0) {
            looser += 1;
        }
        let next_up = up.get(i + 1);
        for d in &down[looser.saturating_sub(1)..] {
            if next_up.is_some_and(|n| n.r0 > d.r0 && n.l0 < d.l0) {
                break;
            }
            let w = u.r0.min(d.r0) - u.l0.max(d.l0);
            if w <= 0.0 || (u.h1 + t_max) * w < best.area {
                break;
            }
            if (u.h1 + d.h1) * w < best.area {
                continue;
            }
            search_box(u, d, &mut best);
        }
    }
    best.found
}

/// Examines the far edges and the two ridges of the box `u × d` (see the module docs). Each segment
/// `p → r` rises in both `y` and `t`, so `Φ ≤ s(r)·w(p)` on it: segments below the best are skipped.
fn search_box(u: &Band, d: &Band, best: &mut Best) {
    let visit = |p: [f64; 2], r: [f64; 2], best: &mut Best| {
        let w = u.right(p[0]).min(d.right(p[1])) - u.left(p[0]).max(d.left(p[1]));
        if (r[0] + r[1]) * w >= best.area {
            line_search(u, d, p, r, best);
        }
    };
    visit([u.h1, d.h0], [u.h1, d.h1], best);
    visit([u.h0, d.h1], [u.h1, d.h1], best);
    if let Some((p, r)) = ridge(u.h0, u.h1, u.r0, u.rs, d.h0, d.h1, d.r0, d.rs) {
        visit(p, r, best);
    }
    if let Some((p, r)) = ridge(u.h0, u.h1, u.l0, u.ls, d.h0, d.h1, d.l0, d.ls) {
        visit(p, r, best);
    }
}

/// The part of the line `f(y) = g(t)` inside `[ya, yb] × [ta, tb]`, where `f(y) = fa + fs·(y − ya)`
/// and `g(t) = ga + gs·(t − ta)` have slopes of the same sign (both envelopes are monotone the same
/// way), so the line, if any, rises in `(y, t)`.
#[allow(clippy::too_many_arguments)]
fn ridge(
    ya: f64,
    yb: f64,
    fa: f64,
    fs: f64,
    ta: f64,
    tb: f64,
    ga: f64,
    gs: f64,
) -> Option<([f64; 2], [f64; 2])> {
    match (fs == 0.0, gs == 0.0) {
        (true, true) => None,
        (false, true) => {
            let y = ya + (ga - fa) / fs;
            (y > ya && y < yb).then_some(([y, ta], [y, tb]))
        }
        (true, false) => {
            let t = ta + (fa - ga) / gs;
            (t > ta && t < tb).then_some(([ya, t], [yb, t]))
        }
        (false, false) => {
            let y_at_ta = ya + (ga - fa) / fs;
            let y_at_tb = ya + (ga + gs * (tb - ta) - fa) / fs;
            let (y0, y1) = (ya.max(y_at_ta), yb.min(y_at_tb));
            if y0.partial_cmp(&y1) != Some(std::cmp::Ordering::Less) {
                return None;
            }
            let t_of = |y: f64| (ta + (fa + fs * (y - ya) - ga) / gs).clamp(ta, tb);
            Some(([y0, t_of(y0)], [y1, t_of(y1)]))
        }
    }
}

/// Maximises `Φ` on the segment from `p = [y, t]` to `r` inside the box `u × d`. Along it, `s` and
/// the four bounds are linear in the parameter `z ∈ [0, 1]`, so `Φ` is a concave-or-convex quadratic
/// on each of at most three sub-intervals separated by the switches `R_u = R_d` and `L_u = L_d`.
fn line_search(u: &Band, d: &Band, p: [f64; 2], r: [f64; 2], best: &mut Best) {
    let lin = |f0: f64, f1: f64| (f0, f1 - f0);
    let s = lin(p[0] + p[1], r[0] + r[1]);
    let ru = lin(u.right(p[0]), u.right(r[0]));
    let rd = lin(d.right(p[1]), d.right(r[1]));
    let lu = lin(u.left(p[0]), u.left(r[0]));
    let ld = lin(d.left(p[1]), d.left(r[1]));
    let switch = |f: (f64, f64), g: (f64, f64)| {
        let den = f.1 - g.1;
        let z = (g.0 - f.0) / den;
        (den != 0.0 && z > 0.0 && z < 1.0).then_some(z)
    };
    let mut cuts = [0.0, 1.0, 1.0, 1.0];
    let mut n = 1;
    for z in [switch(ru, rd), switch(lu, ld)].into_iter().flatten() {
        cuts[n] = z;
        n += 1;
    }
    cuts[..n].sort_unstable_by(f64::total_cmp);
    cuts[n] = 1.0;
    let at = |z: f64| [p[0] + (r[0] - p[0]) * z, p[1] + (r[1] - p[1]) * z];
    let eval = |f: (f64, f64), z: f64| f.0 + f.1 * z;
    for k in 0..n {
        let (za, zb) = (cuts[k], cuts[k + 1]);
        let [y, t] = at(za);
        best.offer(u, d, y, t);
        if zb <= za {
            continue;
        }
        // Regime in the middle of the sub-interval: which bounds are active.
        let zm = 0.5 * (za + zb);
        let rr = if eval(ru, zm) <= eval(rd, zm) { ru } else { rd };
        let ll = if eval(lu, zm) >= eval(ld, zm) { lu } else { ld };
        let w = (rr.0 - ll.0, rr.1 - ll.1);
        let curvature = s.1 * w.1;
        if curvature < 0.0 {
            let z = -(s.0 * w.1 + s.1 * w.0) / (2.0 * curvature);
            if z > za && z < zb {
                let [y, t] = at(z);
                best.offer(u, d, y, t);
            }
        }
    }
    let [y, t] = at(1.0);
    best.offer(u, d, y, t);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The product test classifies like the comparisons it replaces, and `Apart` only when no end
    /// is on the axis (where [`touch`] has nothing to do), on signed zeros, tiny (underflowing) and
    /// huge values, infinities and NaN.
    #[test]
    fn meets_agrees_with_the_comparisons() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-200,
            -1e-200,
            1e200,
            -1e200,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::INFINITY,
            -f64::INFINITY,
            f64::NAN,
        ];
        for u0 in values {
            for u1 in values {
                let crosses = (u0 < 0.0 && u1 > 0.0) || (u0 > 0.0 && u1 < 0.0);
                let m = meets(u0, u1);
                assert_eq!(m == Meets::Crosses, crosses, "{u0:e} {u1:e}");
                if m == Meets::Apart {
                    assert!(u0 != 0.0 && u1 != 0.0, "{u0:e} {u1:e}");
                }
            }
        }
    }
}
