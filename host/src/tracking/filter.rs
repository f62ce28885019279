//! A physical filter over the rolling ball: an extended Kalman filter with a Rauch–Tung–Striebel
//! smoother over the 3D stereo points of continuous capture, and the rest point and holed
//! chance it predicts from the track so far.
//!
//! The model is the putted ball of Penner ("The physics of putting", Can. J. Phys. 80, 2002):
//! it leaves the face sliding without spin; sliding friction μg slows it while spinning it up
//! (for a solid sphere the slip speed `u = v − ωr` falls at 7/2·μg) until it rolls; a rolling
//! ball slows by the green's rolling resistance and is pulled by the slope. The rolling
//! resistance is taken as constant: a Stimpmeter reading S (the distance a ball released at
//! v₀ = 1.83 m/s rolls on the flat, USGA Stimpmeter instructions) gives a = v₀² / 2S, the
//! filter's prior. Its state (base frame, mm, s):
//!
//! | index | state | model |
//! |---|---|---|
//! | 0, 1, 2 | x, y, z of the ball's centre | integrated; z a random walk (the green's height) |
//! | 3, 4 | velocity on the green | −decel along the motion, + slope pull |
//! | 5 | slip speed u | falls at 7/2·m while > 0, then 0 (rolling) |
//! | 6 | sliding deceleration m = μg | random walk |
//! | 7 | rolling resistance a | constant (a slow random walk), prior from the Stimp reading |
//! | 8, 9 | tilt pull (x, y), mm/s² | constant (a slow random walk): the green's overall slope |
//! | 10, 11 | undulation pull (x, y), mm/s² | mean-reverting with the distance rolled |
//!
//! The slope's pull, 5/7·g·grade, is the green's overall tilt plus its undulations: hills and
//! hollows modelled as a zero-mean random field that decorrelates over a length ℓ, so that
//! along the path the undulation pull is a first-order Gauss–Markov process in the distance
//! rolled (it relaxes as e^(−s/ℓ) and is driven by noise of variance 2σ²·ds/ℓ, stationary at
//! σ). Rolling resistance and tilt hold for the whole green: what the ball has shown of them
//! carries ahead, what it has shown of the undulation fades within a few ℓ.
//!
//! The filter linearises the model with its exact Jacobian, taken by forward-mode
//! differentiation of the step function itself ([`propagate_with_jacobian`]: one propagation
//! carrying the gradient of each state), where central differences over the twelve states
//! ([`numeric_jacobian`], kept as the reference) take 24 propagations.
//!
//! Each 3D point is an update of x, y, z with its own covariance, from the triangulation's
//! pixel noise (`Measurement::from_stereo`). A point whose Mahalanobis distance from the
//! prediction exceeds the gate (a mismatched stereo pair, a frame where the putter hid half
//! the ball) is rejected, not averaged in. The forward pass gives the filtered state at every
//! frame for prediction; the backward (RTS) pass, the fixed-interval smoother the badminton
//! landing-point paper in `shared/seeds/` uses after its Kalman filter, gives the smoothed
//! path with its covariance, from which the launch state, the deceleration along the path and
//! the implied local slope are read.

use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Number of states.
pub const N: usize = 12;
pub type State = SVector<f64, N>;
pub type Cov = SMatrix<f64, N, N>;
type M3 = SMatrix<f64, 3, 3>;

const PX: usize = 0;
const PY: usize = 1;
const VX: usize = 3;
const VY: usize = 4;
const U: usize = 5;
/// The least sliding friction a launch is taken back through (see [`Estimate::launch`]).
const MIN_SKID_MU: f64 = 0.1;
const M: usize = 6;
const AR: usize = 7;
const SX: usize = 8;
const SY: usize = 9;
const WX: usize = 10;
const WY: usize = 11;

/// Standard gravity, mm/s².
pub const G_MM_S2: f64 = 9_806.65;
/// The Stimpmeter's release speed, mm/s (USGA: the ball leaves the ramp at 6 ft/s, 1.83 m/s).
pub const STIMP_RELEASE_MM_S: f64 = 1_830.0;
/// Ball radius, mm: the rules' smallest ball, 1.68 in across (Rules of Golf, Equipment Rules).
pub const BALL_RADIUS_MM: f64 = 42.67 / 2.0;
/// A rolling sphere feels 5/7 of the slope's pull (I = 2/5·m·r²).
pub const ROLLING_SHARE: f64 = 5.0 / 7.0;

/// Rolling resistance from a Stimpmeter reading in feet: a = v₀² / 2S, mm/s².
pub fn stimp_deceleration_mm_s2(stimp_ft: f64) -> f64 {
    STIMP_RELEASE_MM_S * STIMP_RELEASE_MM_S / (2.0 * stimp_ft * 304.8)
}

/// The filter's priors and noise.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterConfig {
    /// The green's Stimpmeter reading, feet: the prior of the rolling resistance.
    pub stimp_ft: f64,
    /// 1 σ of the rolling-resistance prior, as a fraction of its value (a reading is good to a
    /// few inches in ten feet; the green varies more).
    pub resistance_sigma_frac: f64,
    /// Prior sliding friction μ and its 1 σ: wide, not a measured value; the skid's frames fix it.
    pub skid_mu: f64,
    pub skid_mu_sigma: f64,
    /// 1 σ of the tilt-pull prior, mm/s².
    pub tilt_sigma_mm_s2: f64,
    /// 1 σ of the undulations' pull about the tilt (the stationary spread of the field),
    /// mm/s², and their correlation length, mm.
    pub undulation_sigma_mm_s2: f64,
    pub undulation_length_mm: f64,
    /// White acceleration noise on the velocity, (mm/s²)²·s: the bumps the model leaves out.
    pub q_accel: f64,
    /// Random-walk rates, (unit)²/s, of the tilt pull, rolling resistance, sliding
    /// deceleration, slip speed and height.
    pub q_tilt: f64,
    pub q_resistance: f64,
    pub q_skid: f64,
    pub q_slip: f64,
    pub q_height: f64,
    /// Mahalanobis gate on a 3D point (χ² with 3 degrees of freedom; 16.3 is p = 0.001).
    pub gate_chi2: f64,
    /// After this many rejections in a row the filter takes the next point anyway, widening its
    /// covariance: the ball, not the points, has gone somewhere else.
    pub max_rejects_in_row: u32,
    /// Longest model step, s.
    pub substep_s: f64,
    /// Within this long of the predicted end of the skid (and three times as long after it)
    /// the velocity noise is `switch_accel_factor` times larger.
    pub switch_window_s: f64,
    pub switch_accel_factor: f64,
    /// How many undulation lengths of observed roll the prior undulation spread counts as
    /// when the prediction weighs it against the spread the roll has shown ([`GreenAhead`]).
    pub undulation_prior_lengths: f64,
}

impl Default for FilterConfig {
    fn default() -> Self {
        FilterConfig {
            stimp_ft: 10.0,
            resistance_sigma_frac: 0.05,
            skid_mu: 0.2,
            skid_mu_sigma: 0.1,
            // Priors, not measurements: a green falls by about 1 % for drainage, its hills and
            // hollows add about half a percent over half a metre or so; the roll refines both.
            tilt_sigma_mm_s2: ROLLING_SHARE * G_MM_S2 * 0.01,
            undulation_sigma_mm_s2: ROLLING_SHARE * G_MM_S2 * 0.005,
            undulation_length_mm: 500.0,
            q_accel: 4.0e3,
            q_tilt: 1.0,
            q_resistance: 1.0,
            q_skid: 1.0e6,
            q_slip: 1.0e5,
            q_height: 1.0,
            gate_chi2: 16.27,
            max_rejects_in_row: 6,
            substep_s: 0.004,
            switch_window_s: 0.05,
            switch_accel_factor: 30.0,
            undulation_prior_lengths: 4.0,
        }
    }
}

/// One 3D point of the ball with its covariance (mm, mm²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    pub t_s: f64,
    pub p_mm: [f64; 3],
    pub cov: [[f64; 3]; 3],
}

impl Measurement {
    /// A point from a stereo pair, its covariance propagated from `sigma_px` of noise on each
    /// of the four pixel coordinates through `triangulate` by central differences. `None` when
    /// the pair or a perturbed pair does not triangulate.
    pub fn from_stereo<E>(
        t_s: f64,
        left: [f64; 2],
        right: [f64; 2],
        sigma_px: f64,
        mut triangulate: impl FnMut([f64; 2], [f64; 2]) -> Result<[f64; 3], E>,
    ) -> Option<Measurement> {
        let p = triangulate(left, right).ok()?;
        let mut cov = [[0.0; 3]; 3];
        let h = 0.5;
        for k in 0..4 {
            let mut lp = left;
            let mut rp = right;
            let mut lm = left;
            let mut rm = right;
            if k < 2 {
                lp[k] += h;
                lm[k] -= h;
            } else {
                rp[k - 2] += h;
                rm[k - 2] -= h;
            }
            let a = triangulate(lp, rp).ok()?;
            let b = triangulate(lm, rm).ok()?;
            let d: [f64; 3] = std::array::from_fn(|i| (a[i] - b[i]) / (2.0 * h));
            for (i, row) in cov.iter_mut().enumerate() {
                for (j, c) in row.iter_mut().enumerate() {
                    *c += sigma_px * sigma_px * d[i] * d[j];
                }
            }
        }
        Some(Measurement { t_s, p_mm: p, cov })
    }

    /// A point with an isotropic σ (tests and synthetic tracks).
    pub fn isotropic(t_s: f64, p_mm: [f64; 3], sigma_mm: f64) -> Measurement {
        let s2 = sigma_mm * sigma_mm;
        Measurement {
            t_s,
            p_mm,
            cov: [[s2, 0.0, 0.0], [0.0, s2, 0.0], [0.0, 0.0, s2]],
        }
    }
}

/// The model's deterministic step: the state `dt` seconds on, the undulation pull relaxing
/// over `length_mm` of roll.
pub fn propagate(x: &State, dt: f64, substep_s: f64, length_mm: f64) -> State {
    let mut x = *x;
    propagate_in(&mut x, &mut NoTangent::<false>, dt, substep_s, length_mm);
    x
}

/// [`propagate`] and its Jacobian (∂ state after / ∂ state before), by forward-mode
/// differentiation of the same step: the state is bit-identical to [`propagate`]'s, the
/// Jacobian exact for the branch each step takes (the model is piecewise smooth: a ball that
/// stops, starts or ends its skid within a step takes that branch's derivative).
pub fn propagate_with_jacobian(x: &State, dt: f64, substep_s: f64, length_mm: f64) -> (State, Cov) {
    let mut x = *x;
    let mut j = Jacobian::identity();
    propagate_in(&mut x, &mut j, dt, substep_s, length_mm);
    (x, Cov::from_fn(|r, c| j.0[r][c]))
}

fn propagate_in<T: Tangent>(x: &mut State, t: &mut T, dt: f64, substep_s: f64, length_mm: f64) {
    let n = (dt / substep_s).ceil().max(1.0);
    let h = dt / n;
    for _ in 0..n as usize {
        step(x, t, h, length_mm);
    }
}

/// What the model's step carries besides the state: nothing ([`NoTangent`]: the plain
/// propagation, every derivative compiled away) or the gradient of each state with respect
/// to the starting state ([`Jacobian`]). One step function serves both, so the Jacobian is the
/// derivative of exactly the code that propagates.
trait Tangent {
    /// The gradient of one state (a row of the Jacobian).
    type R: Copy;
    fn get(&self, i: usize) -> Self::R;
    fn set(&mut self, i: usize, r: Self::R);
    fn zero() -> Self::R;
    /// Σ cₖ·rₖ.
    fn lin<const K: usize>(terms: [(f64, Self::R); K]) -> Self::R;
    /// Steer each step's friction by the velocity half way through it (the explicit
    /// midpoint rule: second order in the step) rather than by the velocity at its start.
    /// Only for steps that carry no gradient, whose formulas are the start's.
    const MIDPOINT: bool = false;
}

/// No gradient; with `MIDPOINT` the friction steered by the midpoint velocity
/// ([`Tangent::MIDPOINT`]), as the prediction's roll-outs, whose steps are long, take it.
struct NoTangent<const MIDPOINT: bool>;

impl<const MIDPOINT: bool> Tangent for NoTangent<MIDPOINT> {
    type R = ();
    #[inline(always)]
    fn get(&self, _: usize) {}
    #[inline(always)]
    fn set(&mut self, _: usize, _: ()) {}
    #[inline(always)]
    fn zero() {}
    #[inline(always)]
    fn lin<const K: usize>(_: [(f64, ()); K]) {}
    const MIDPOINT: bool = MIDPOINT;
}

/// Rows of ∂ state / ∂ starting state.
struct Jacobian([[f64; N]; N]);

impl Jacobian {
    fn identity() -> Self {
        Jacobian(std::array::from_fn(|r| {
            std::array::from_fn(|c| f64::from(u8::from(r == c)))
        }))
    }
}

impl Tangent for Jacobian {
    type R = [f64; N];
    #[inline(always)]
    fn get(&self, i: usize) -> [f64; N] {
        self.0[i]
    }
    #[inline(always)]
    fn set(&mut self, i: usize, r: [f64; N]) {
        self.0[i] = r;
    }
    #[inline(always)]
    fn zero() -> [f64; N] {
        [0.0; N]
    }
    #[inline(always)]
    fn lin<const K: usize>(terms: [(f64, [f64; N]); K]) -> [f64; N] {
        let mut out = [0.0; N];
        for (c, r) in terms {
            for (o, v) in out.iter_mut().zip(r) {
                *o += c * v;
            }
        }
        out
    }
}

/// The slope's pull on the ball: tilt plus undulation.
fn pull(x: &State) -> [f64; 2] {
    [x[SX] + x[WX], x[SY] + x[WY]]
}

/// Is the model ball at rest for good (stopped, and the slope cannot start it)?
fn at_rest(x: &State) -> bool {
    let p = pull(x);
    x[VX] == 0.0 && x[VY] == 0.0 && norm(p[0], p[1]) <= x[AR].max(0.0)
}

/// Length of (a, b). The model's lengths and speeds are millimetres and millimetres a second,
/// far from overflow or underflow, so the plain square root serves where `hypot`'s care for
/// extreme magnitudes would cost a third of the roll-out's time.
#[inline]
fn norm(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

/// `x[i].max(0.0)` and its gradient.
#[inline(always)]
fn clamped<T: Tangent>(x: &State, t: &T, i: usize) -> (f64, T::R) {
    if x[i] > 0.0 {
        (x[i], t.get(i))
    } else {
        (x[i].max(0.0), T::zero())
    }
}

#[inline(always)]
fn step<T: Tangent>(x: &mut State, t: &mut T, h: f64, length_mm: f64) {
    let before = [x[PX], x[PY]];
    let before_d = [t.get(PX), t.get(PY)];
    roll_step(x, t, h);
    if !length_mm.is_finite() {
        // The roll-outs set the undulation themselves and hold it over the step.
        return;
    }
    let (ex, ey) = (x[PX] - before[0], x[PY] - before[1]);
    let ds = norm(ex, ey);
    if ds > 0.0 {
        let ell = length_mm.max(1e-9);
        let k = (-ds / ell).exp();
        let dds = T::lin([
            (ex / ds, t.get(PX)),
            (-ex / ds, before_d[0]),
            (ey / ds, t.get(PY)),
            (-ey / ds, before_d[1]),
        ]);
        let dk = T::lin([(-k / ell, dds)]);
        let (wx, wy) = (x[WX], x[WY]);
        x[WX] *= k;
        x[WY] *= k;
        t.set(WX, T::lin([(k, t.get(WX)), (wx, dk)]));
        t.set(WY, T::lin([(k, t.get(WY)), (wy, dk)]));
    }
}

#[inline(always)]
fn roll_step<T: Tangent>(x: &mut State, t: &mut T, h: f64) {
    let (u, du) = clamped(x, t, U);
    let (m, dm) = clamped(x, t, M);
    // (Moving: the square of the speed is positive exactly when the speed is.)
    if u > 0.0 && m > 0.0 && x[VX] * x[VX] + x[VY] * x[VY] > 0.0 {
        // The slip vanishes after u / (7/2·m): skid until then, roll for the rest of the step,
        // so the model (and its Jacobian) is continuous in u.
        let skid = u / (3.5 * m);
        let dskid = T::lin([(1.0 / (3.5 * m), du), (-skid / m, dm)]);
        if skid < h {
            advance(x, t, skid, dskid, m, dm);
            x[U] = 0.0;
            t.set(U, T::zero());
            let (ar, dar) = clamped(x, t, AR);
            advance(x, t, h - skid, T::lin([(-1.0, dskid)]), ar, dar);
        } else {
            advance(x, t, h, T::zero(), m, dm);
            let left = u - 3.5 * m * h;
            x[U] = left.max(0.0);
            let d = if left > 0.0 {
                T::lin([(1.0, du), (-3.5 * h, dm)])
            } else {
                T::zero()
            };
            t.set(U, d);
        }
        return;
    }
    x[U] = 0.0;
    t.set(U, T::zero());
    let (ar, dar) = clamped(x, t, AR);
    advance(x, t, h, T::zero(), ar, dar);
}

/// Move the ball `h` seconds against friction `decel` along its motion, with the slope's pull.
/// `dh` and `ddecel` are the gradients of `h` and `decel`.
#[inline(always)]
fn advance<T: Tangent>(x: &mut State, t: &mut T, h: f64, dh: T::R, decel: f64, ddecel: T::R) {
    let (vx, vy) = (x[VX], x[VY]);
    let (dvx, dvy) = (t.get(VX), t.get(VY));
    let speed = norm(vx, vy);
    let [sx, sy] = pull(x);
    let dsx = T::lin([(1.0, t.get(SX)), (1.0, t.get(WX))]);
    let dsy = T::lin([(1.0, t.get(SY)), (1.0, t.get(WY))]);
    let (ar, dar) = clamped(x, t, AR);
    if speed == 0.0 {
        let pull = norm(sx, sy);
        if pull > ar {
            // The slope overcomes rolling resistance: it starts rolling downhill.
            let k = (pull - ar) / pull;
            let dpull = T::lin([(sx / pull, dsx), (sy / pull, dsy)]);
            let dk = T::lin([(ar / (pull * pull), dpull), (-1.0 / pull, dar)]);
            x[VX] = sx * k * h;
            x[VY] = sy * k * h;
            let dvx = T::lin([(k * h, dsx), (sx * h, dk), (sx * k, dh)]);
            let dvy = T::lin([(k * h, dsy), (sy * h, dk), (sy * k, dh)]);
            t.set(VX, dvx);
            t.set(VY, dvy);
            x[PX] += 0.5 * x[VX] * h;
            x[PY] += 0.5 * x[VY] * h;
            t.set(
                PX,
                T::lin([(1.0, t.get(PX)), (0.5 * h, dvx), (0.5 * x[VX], dh)]),
            );
            t.set(
                PY,
                T::lin([(1.0, t.get(PY)), (0.5 * h, dvy), (0.5 * x[VY], dh)]),
            );
        }
        return;
    }
    let (dx, dy) = if T::MIDPOINT {
        midpoint_direction([vx, vy], speed, [sx, sy], decel, h)
    } else {
        (vx / speed, vy / speed)
    };
    let dspeed = T::lin([(dx, dvx), (dy, dvy)]);
    let s2 = speed * speed;
    let ddx = T::lin([(1.0 / speed, dvx), (-vx / s2, dspeed)]);
    let ddy = T::lin([(1.0 / speed, dvy), (-vy / s2, dspeed)]);
    let along = speed + (sx * dx + sy * dy - decel) * h;
    if along <= 0.0 && norm(sx, sy) <= decel {
        // Friction cancels the speed within the step: it stops where the speed reaches zero.
        let q = sx * dx + sy * dy;
        let den = decel - q;
        let tau = speed / den.max(1e-9);
        let dden = if den > 1e-9 {
            let dq = T::lin([(dx, dsx), (sx, ddx), (dy, dsy), (sy, ddy)]);
            T::lin([(1.0, ddecel), (-1.0, dq)])
        } else {
            T::zero()
        };
        let den = den.max(1e-9);
        let dtau = T::lin([(1.0 / den, dspeed), (-tau / den, dden)]);
        x[PX] += 0.5 * vx * tau;
        x[PY] += 0.5 * vy * tau;
        t.set(
            PX,
            T::lin([(1.0, t.get(PX)), (0.5 * tau, dvx), (0.5 * vx, dtau)]),
        );
        t.set(
            PY,
            T::lin([(1.0, t.get(PY)), (0.5 * tau, dvy), (0.5 * vy, dtau)]),
        );
        x[VX] = 0.0;
        x[VY] = 0.0;
        x[U] = 0.0;
        t.set(VX, T::zero());
        t.set(VY, T::zero());
        t.set(U, T::zero());
        return;
    }
    let ax = -decel * dx + sx;
    let ay = -decel * dy + sy;
    let dax = T::lin([(-dx, ddecel), (-decel, ddx), (1.0, dsx)]);
    let day = T::lin([(-dy, ddecel), (-decel, ddy), (1.0, dsy)]);
    x[PX] += vx * h + 0.5 * ax * h * h;
    x[PY] += vy * h + 0.5 * ay * h * h;
    let hh = 0.5 * h * h;
    t.set(
        PX,
        T::lin([(1.0, t.get(PX)), (h, dvx), (hh, dax), (vx + ax * h, dh)]),
    );
    t.set(
        PY,
        T::lin([(1.0, t.get(PY)), (h, dvy), (hh, day), (vy + ay * h, dh)]),
    );
    x[VX] += ax * h;
    x[VY] += ay * h;
    t.set(VX, T::lin([(1.0, dvx), (h, dax), (ax, dh)]));
    t.set(VY, T::lin([(1.0, dvy), (h, day), (ay, dh)]));
}

/// The direction of the velocity half way through a step of `h` s from `v` (speed `speed`,
/// not zero) under the pull `pull` and friction `decel` along the motion; the start's if the
/// ball would stop or turn back within the first half.
#[inline(always)]
fn midpoint_direction(v: [f64; 2], speed: f64, pull: [f64; 2], decel: f64, h: f64) -> (f64, f64) {
    let (ux, uy) = (v[0] / speed, v[1] / speed);
    let hx = v[0] + (pull[0] - decel * ux) * 0.5 * h;
    let hy = v[1] + (pull[1] - decel * uy) * 0.5 * h;
    let n = norm(hx, hy);
    if hx * v[0] + hy * v[1] > 0.0 && n > 0.0 {
        (hx / n, hy / n)
    } else {
        (ux, uy)
    }
}

/// The model's Jacobian over `dt` by central differences: the reference the analytic one
/// ([`propagate_with_jacobian`]) is tested against, 24 propagations where that takes one.
pub fn numeric_jacobian(x: &State, dt: f64, substep_s: f64, length_mm: f64) -> Cov {
    numeric_jacobian_scaled(x, dt, substep_s, length_mm, 1.0)
}

/// [`numeric_jacobian`] with its steps `scale` times as long.
fn numeric_jacobian_scaled(x: &State, dt: f64, substep_s: f64, length_mm: f64, scale: f64) -> Cov {
    let mut f = Cov::zeros();
    for k in 0..N {
        let e = scale * (1e-4 * x[k].abs()).max(1e-3);
        let mut a = *x;
        let mut b = *x;
        a[k] += e;
        b[k] -= e;
        let fa = propagate(&a, dt, substep_s, length_mm);
        let fb = propagate(&b, dt, substep_s, length_mm);
        f.set_column(k, &((fa - fb) / (2.0 * e)));
    }
    f
}

/// F P Fᵀ for a symmetric P, skipping F's zero entries: the model's Jacobian has the
/// identity's rows for the states its step holds (height, sliding and rolling friction, tilt)
/// and few entries in the others, so this is about half the work of the two full products.
fn sandwich(f: &Cov, p: &Cov) -> Cov {
    // The nonzero entries of each row of F: (column, value), and how many.
    let mut nz = [([(0usize, 0.0f64); N], 0usize); N];
    for (r, (entries, len)) in nz.iter_mut().enumerate() {
        for k in 0..N {
            let v = f[(r, k)];
            if v != 0.0 {
                entries[*len] = (k, v);
                *len += 1;
            }
        }
    }
    // M Fᵀ, column by column: column r is Σₖ F[r, k]·M[:, k].
    let times_ft = |m: &Cov| {
        let mut out = Cov::zeros();
        for (r, (entries, len)) in nz.iter().enumerate() {
            let mut col = out.column_mut(r);
            for &(k, v) in &entries[..*len] {
                col.axpy(v, &m.column(k), 1.0);
            }
        }
        out
    };
    // P symmetric: (P Fᵀ)ᵀ = F P, and (F P) Fᵀ is the sandwich.
    let fp = times_ft(p).transpose();
    times_ft(&fp)
}

/// What the filter holds at one time: state and covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub t_s: f64,
    pub x: State,
    pub p: Cov,
}

impl Estimate {
    pub fn position_mm(&self) -> [f64; 3] {
        [self.x[0], self.x[1], self.x[2]]
    }

    pub fn velocity_mm_s(&self) -> [f64; 2] {
        [self.x[VX], self.x[VY]]
    }

    pub fn speed_mm_s(&self) -> f64 {
        self.x[VX].hypot(self.x[VY])
    }

    /// Still skidding (slip speed above 1 mm/s)?
    pub fn skidding(&self) -> bool {
        self.x[U] > 1.0
    }

    /// The deceleration along the motion, mm/s² (positive slowing): friction (sliding or
    /// rolling) less the slope's pull along the path.
    pub fn deceleration_mm_s2(&self) -> f64 {
        let s = self.speed_mm_s();
        let friction = if self.skidding() {
            self.x[M]
        } else {
            self.x[AR]
        };
        let p = pull(&self.x);
        if s > 0.0 {
            friction - (p[0] * self.x[VX] + p[1] * self.x[VY]) / s
        } else {
            friction
        }
    }

    /// The local slope the pull implies: grade (rise over run) downhill towards +x and +y.
    pub fn slope_grade(&self) -> [f64; 2] {
        let k = ROLLING_SHARE * G_MM_S2;
        let p = pull(&self.x);
        [p[0] / k, p[1] / k]
    }

    /// The green's overall slope as estimated so far, grade downhill towards +x and +y.
    pub fn tilt_grade(&self) -> [f64; 2] {
        let k = ROLLING_SHARE * G_MM_S2;
        [self.x[SX] / k, self.x[SY] / k]
    }

    pub fn rolling_resistance_mm_s2(&self) -> f64 {
        self.x[AR]
    }

    /// 2×2 covariance of the position on the green.
    pub fn position_cov(&self) -> [[f64; 2]; 2] {
        [
            [self.p[(0, 0)], self.p[(0, 1)]],
            [self.p[(1, 0)], self.p[(1, 1)]],
        ]
    }

    /// The launch the model implies: going back from here through the skid to where the slip
    /// speed equalled the speed (no spin off the face). Time, point, speed and direction (rad,
    /// from +x towards +y).
    pub fn launch(&self) -> Launch {
        let v = self.speed_mm_s();
        let u = self.x[U].max(0.0);
        // The sliding deceleration is a random walk in the filter and may wander low when the
        // skid is barely seen; taken back through a friction below any green's, the launch
        // would move seconds (and metres) before the stroke. Floored at half the lowest μ
        // Penner (2002) measured on greens (0.2).
        let m = self.x[M].max(MIN_SKID_MU * G_MM_S2);
        let tau = ((v - u) / (2.5 * m)).max(0.0);
        let dir = self.x[VY].atan2(self.x[VX]);
        let back = v * tau + 0.5 * m * tau * tau;
        Launch {
            t_s: self.t_s - tau,
            p_mm: [
                self.x[PX] - back * dir.cos(),
                self.x[PY] - back * dir.sin(),
                self.x[2],
            ],
            speed_mm_s: v + m * tau,
            direction_rad: dir,
            speed_sigma_mm_s: (self.p[(VX, VX)] * dir.cos().powi(2)
                + self.p[(VY, VY)] * dir.sin().powi(2)
                + 2.0 * self.p[(VX, VY)] * dir.cos() * dir.sin())
            .max(0.0)
            .sqrt(),
        }
    }
}

/// The ball as it left the putter.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Launch {
    pub t_s: f64,
    pub p_mm: [f64; 3],
    pub speed_mm_s: f64,
    /// Radians from +x towards +y (base frame).
    pub direction_rad: f64,
    /// 1 σ of the speed at the first tracked point.
    pub speed_sigma_mm_s: f64,
}

/// What became of one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Update {
    /// Kept to start the filter.
    Initialising,
    /// Taken, with its squared Mahalanobis distance.
    Accepted { d2: f64 },
    /// Outside the gate: not used.
    Rejected { d2: f64 },
}

#[derive(Debug, Clone)]
struct Step {
    prior: Estimate,
    post: Estimate,
    /// Jacobian from the previous step's posterior to this prior.
    f: Cov,
    /// The slope felt along the rolled path up to this point.
    felt: SlopeFelt,
}

/// The extended Kalman filter. Feed it points in time order with [`BallFilter::update`].
#[derive(Debug, Clone)]
pub struct BallFilter {
    cfg: FilterConfig,
    /// Where the ball was addressed, when known: the skid since then sets the slip prior.
    start_mm: Option<[f64; 2]>,
    pending: Vec<Measurement>,
    steps: Vec<Step>,
    rejected: usize,
    rejects_in_row: u32,
    /// When the filtered ball started rolling.
    rolling_since: Option<f64>,
    /// The slope the rolling ball has felt so far.
    felt: SlopeFelt,
    /// Linearise by central differences ([`numeric_jacobian`]) instead of the analytic
    /// Jacobian: the reference the filter's outputs are compared against.
    numeric_jacobian: bool,
}

/// Distance-weighted sums of the filtered slope pull along the rolled path: what the green
/// has shown of itself.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SlopeFelt {
    /// Rolled distance, mm.
    pub length_mm: f64,
    /// ∫ pull ds, (mm/s²)·mm.
    pub sum: [f64; 2],
    /// ∫ |pull|² ds.
    pub sum_sq: f64,
}

impl BallFilter {
    pub fn new(cfg: FilterConfig, start_mm: Option<[f64; 2]>) -> Self {
        BallFilter {
            cfg,
            start_mm,
            pending: Vec::new(),
            steps: Vec::new(),
            rejected: 0,
            rejects_in_row: 0,
            rolling_since: None,
            felt: SlopeFelt::default(),
            numeric_jacobian: false,
        }
    }

    /// The same filter linearised by central differences ([`numeric_jacobian`]), the
    /// reference for the analytic Jacobian: outputs agree to rounding.
    pub fn with_numeric_jacobian(mut self) -> Self {
        self.numeric_jacobian = true;
        self
    }

    /// What the prediction may assume about the green ahead, from the roll so far.
    pub fn ahead(&self) -> GreenAhead {
        GreenAhead::from_felt(&self.cfg, &self.felt)
    }

    pub fn config(&self) -> &FilterConfig {
        &self.cfg
    }

    /// The latest filtered estimate, once started.
    pub fn current(&self) -> Option<&Estimate> {
        self.steps.last().map(|s| &s.post)
    }

    /// Time of the first accepted point, once started.
    pub fn first_time(&self) -> Option<f64> {
        self.steps.first().map(|s| s.post.t_s)
    }

    /// Points rejected by the gate so far.
    pub fn rejected(&self) -> usize {
        self.rejected
    }

    /// Points taken so far.
    pub fn accepted(&self) -> usize {
        self.steps.len()
    }

    /// The filter as it stood once it had taken accepted point `k` (from 0): the estimate
    /// then, and what a prediction could then assume of the green ahead.
    pub fn at_point(&self, k: usize) -> Option<(&Estimate, GreenAhead)> {
        let s = self.steps.get(k)?;
        Some((&s.post, GreenAhead::from_felt(&self.cfg, &s.felt)))
    }

    /// The last accepted point taken at or before `t_s`, if any.
    pub fn last_point_by(&self, t_s: f64) -> Option<usize> {
        self.steps
            .partition_point(|s| s.post.t_s <= t_s)
            .checked_sub(1)
    }

    pub fn update(&mut self, m: &Measurement) -> Update {
        if self.steps.is_empty() {
            return self.initialise(m);
        }
        let last = self.steps[self.steps.len() - 1].post;
        let dt = m.t_s - last.t_s;
        if !dt.is_finite() || dt <= 0.0 {
            self.rejected += 1;
            return Update::Rejected { d2: f64::INFINITY };
        }
        let ell = self.cfg.undulation_length_mm;
        let (x, f) = if self.numeric_jacobian {
            (
                propagate(&last.x, dt, self.cfg.substep_s, ell),
                numeric_jacobian(&last.x, dt, self.cfg.substep_s, ell),
            )
        } else {
            propagate_with_jacobian(&last.x, dt, self.cfg.substep_s, ell)
        };
        // Around the end of the skid the switch from sliding to rolling friction is where the
        // model is least sure when things happen: let the velocity, not the slope, take it.
        let u = last.x[U];
        let near_switch = (u > 0.0 && u < 3.5 * last.x[M].max(1.0) * self.cfg.switch_window_s)
            || self
                .rolling_since
                .is_some_and(|t| m.t_s - t < self.cfg.switch_window_s * 3.0);
        let travel = (x[PX] - last.x[PX]).hypot(x[PY] - last.x[PY]);
        let mut p = sandwich(&f, &last.p) + self.process_noise(dt, travel, u > 0.0, near_switch);
        if self.rejects_in_row >= self.cfg.max_rejects_in_row {
            // Lost: widen the position and velocity so the next point is taken.
            for k in [0, 1, 2] {
                p[(k, k)] += 100.0 * 100.0;
            }
            for k in [VX, VY] {
                p[(k, k)] += 500.0 * 500.0;
            }
        }
        let prior = Estimate { t_s: m.t_s, x, p };
        let z = SVector::<f64, 3>::from_row_slice(&m.p_mm);
        let r = M3::from_fn(|i, j| m.cov[i][j]);
        let hx = SVector::<f64, 3>::new(x[0], x[1], x[2]);
        let y = z - hx;
        let s = p.fixed_view::<3, 3>(0, 0).into_owned() + r;
        let Some(s_inv) = s.try_inverse() else {
            self.rejected += 1;
            return Update::Rejected { d2: f64::INFINITY };
        };
        let d2 = (y.transpose() * s_inv * y)[(0, 0)];
        if d2 > self.cfg.gate_chi2 && self.rejects_in_row < self.cfg.max_rejects_in_row {
            self.rejected += 1;
            self.rejects_in_row += 1;
            return Update::Rejected { d2 };
        }
        self.rejects_in_row = 0;
        let pht = p.fixed_view::<N, 3>(0, 0).into_owned();
        let k = pht * s_inv;
        let mut xn = x + k * y;
        xn[U] = xn[U].max(0.0);
        // Joseph form keeps the covariance symmetric and positive:
        // (I − KH) P (I − KH)ᵀ + K R Kᵀ. H picks the position, so with A = (I − KH) P =
        // P − K·P[0..3, :] it is A − (A[:, 0..3] − K R)·Kᵀ, a tenth of the full products.
        let a = p - k * p.fixed_view::<3, N>(0, 0);
        let pn = a - (a.fixed_view::<N, 3>(0, 0) - k * r) * k.transpose();
        let mut pn = 0.5 * (pn + pn.transpose());
        if xn[U] <= 0.0 {
            // Rolling: the slip is known to be zero from here on.
            xn[U] = 0.0;
            self.rolling_since.get_or_insert(m.t_s);
            for k in 0..N {
                pn[(U, k)] = 0.0;
                pn[(k, U)] = 0.0;
            }
        }
        if xn[U] <= 0.0 {
            let ds = (xn[PX] - last.x[PX]).hypot(xn[PY] - last.x[PY]);
            self.felt.length_mm += ds;
            self.felt.sum[0] += xn[WX] * ds;
            self.felt.sum[1] += xn[WY] * ds;
            self.felt.sum_sq += (xn[WX] * xn[WX] + xn[WY] * xn[WY]) * ds;
        }
        self.steps.push(Step {
            prior,
            post: Estimate {
                t_s: m.t_s,
                x: xn,
                p: pn,
            },
            f,
            felt: self.felt,
        });
        Update::Accepted { d2 }
    }

    fn process_noise(&self, dt: f64, travel_mm: f64, skidding: bool, near_switch: bool) -> Cov {
        let c = &self.cfg;
        let mut q = Cov::zeros();
        let qa = if near_switch {
            c.q_accel * c.switch_accel_factor
        } else {
            c.q_accel
        };
        for (p, v) in [(PX, VX), (PY, VY)] {
            q[(p, p)] = qa * dt.powi(3) / 3.0;
            q[(p, v)] = qa * dt.powi(2) / 2.0;
            q[(v, p)] = q[(p, v)];
            q[(v, v)] = qa * dt;
        }
        q[(2, 2)] = c.q_height * dt;
        // Once rolling, the ball rolls: the slip stays zero (a skid does not restart).
        if skidding {
            q[(U, U)] = c.q_slip * dt;
        }
        q[(M, M)] = c.q_skid * dt;
        q[(AR, AR)] = c.q_resistance * dt;
        q[(SX, SX)] = c.q_tilt * dt;
        q[(SY, SY)] = c.q_tilt * dt;
        // The undulation field's Gauss–Markov drive over the distance rolled, exact for the
        // relaxation e^(−s/ℓ): σ²·(1 − e^(−2s/ℓ)).
        let ell = c.undulation_length_mm.max(1e-9);
        let qw = c.undulation_sigma_mm_s2.powi(2) * (1.0 - (-2.0 * travel_mm / ell).exp());
        q[(WX, WX)] = qw;
        q[(WY, WY)] = qw;
        q
    }

    /// Three points start the filter: the first is the initial position, the chord to the
    /// third the initial velocity; the second and third are then filtered as usual. Three
    /// points that do not agree on a speed (one of them a mismatched pair) are dropped oldest
    /// first until three do.
    fn initialise(&mut self, m: &Measurement) -> Update {
        self.pending.push(*m);
        if self.pending.len() < 3 {
            return Update::Initialising;
        }
        let [a, b, c] = [self.pending[0], self.pending[1], self.pending[2]];
        let chord = |p: &Measurement, q: &Measurement| {
            let dt = q.t_s - p.t_s;
            [(q.p_mm[0] - p.p_mm[0]) / dt, (q.p_mm[1] - p.p_mm[1]) / dt]
        };
        let (v1, v2) = (chord(&a, &b), chord(&b, &c));
        let sp = |v: [f64; 2]| v[0].hypot(v[1]);
        let noise = |p: &Measurement, q: &Measurement| {
            let s = (p.cov[0][0] + p.cov[1][1] + q.cov[0][0] + q.cov[1][1]).sqrt();
            s / (q.t_s - p.t_s)
        };
        let tol = 5.0 * (noise(&a, &b) + noise(&b, &c)) + 300.0;
        if !(b.t_s > a.t_s && c.t_s > b.t_s)
            || (v1[0] - v2[0]).hypot(v1[1] - v2[1]) > tol
            || !sp(v1).is_finite()
        {
            self.pending.remove(0);
            self.rejected += 1;
            return Update::Initialising;
        }
        let v = chord(&a, &c);
        let speed = sp(v);
        let c_ = &self.cfg;
        let ar = stimp_deceleration_mm_s2(c_.stimp_ft);
        let m_mu = c_.skid_mu * G_MM_S2;
        // Slip: from the distance skidded since address at the prior μg when the start is
        // known (v₀² = v² + 2·m·d, u = 3.5·v − 2.5·v₀), else half the speed; wide either way.
        let u0 = match self.start_mm {
            Some(s) => {
                let d = (a.p_mm[0] - s[0]).hypot(a.p_mm[1] - s[1]);
                let v0 = (speed * speed + 2.0 * m_mu * d).sqrt();
                (3.5 * speed - 2.5 * v0).max(0.0)
            }
            None => 0.5 * speed,
        };
        // The chord is the mean velocity over a→c; at a the ball was faster by the
        // deceleration over half the span (skidding, at the prior μg, when it slips).
        let dt_ac = c.t_s - a.t_s;
        let decel0 = if u0 > 0.0 { m_mu } else { ar };
        let k = if speed > 0.0 {
            (speed + 0.5 * decel0 * dt_ac) / speed
        } else {
            1.0
        };
        let mut x = State::zeros();
        x[0] = a.p_mm[0];
        x[1] = a.p_mm[1];
        x[2] = a.p_mm[2];
        x[VX] = v[0] * k;
        x[VY] = v[1] * k;
        x[U] = u0;
        x[M] = m_mu;
        x[AR] = ar;
        let mut p = Cov::zeros();
        for i in 0..3 {
            for j in 0..3 {
                p[(i, j)] = a.cov[i][j];
            }
        }
        let dt = c.t_s - a.t_s;
        let sv = noise(&a, &c) + 0.5 * m_mu * dt + 50.0;
        p[(VX, VX)] = sv * sv;
        p[(VY, VY)] = sv * sv;
        p[(U, U)] = (0.4 * speed + 100.0).powi(2);
        p[(M, M)] = (c_.skid_mu_sigma * G_MM_S2).powi(2);
        p[(AR, AR)] = (c_.resistance_sigma_frac * ar).powi(2);
        p[(SX, SX)] = c_.tilt_sigma_mm_s2.powi(2);
        p[(SY, SY)] = c_.tilt_sigma_mm_s2.powi(2);
        p[(WX, WX)] = c_.undulation_sigma_mm_s2.powi(2);
        p[(WY, WY)] = c_.undulation_sigma_mm_s2.powi(2);
        let first = Estimate { t_s: a.t_s, x, p };
        self.steps.push(Step {
            prior: first,
            post: first,
            f: Cov::identity(),
            felt: self.felt,
        });
        self.pending.clear();
        self.update(&b);
        self.update(&c);
        Update::Accepted { d2: 0.0 }
    }

    /// The filtered estimate at every accepted point, in time order.
    pub fn filtered(&self) -> Vec<Estimate> {
        self.steps.iter().map(|s| s.post).collect()
    }

    /// The RTS-smoothed estimate at every accepted point, in time order.
    pub fn smoothed(&self) -> Vec<Estimate> {
        let n = self.steps.len();
        if n == 0 {
            return Vec::new();
        }
        let mut out = vec![self.steps[n - 1].post; n];
        for k in (0..n - 1).rev() {
            let post = &self.steps[k].post;
            let next = &self.steps[k + 1];
            let Some(pinv) = next.prior.p.try_inverse() else {
                out[k] = *post;
                continue;
            };
            let c = post.p * next.f.transpose() * pinv;
            let xs = post.x + c * (out[k + 1].x - next.prior.x);
            let ps = post.p + c * (out[k + 1].p - next.prior.p) * c.transpose();
            out[k] = Estimate {
                t_s: post.t_s,
                x: xs,
                p: 0.5 * (ps + ps.transpose()),
            };
        }
        out
    }
}

/// The cup as the prediction sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CupModel {
    pub centre_mm: [f64; 2],
    pub radius_mm: f64,
    /// Covariance of the measured centre on the green, mm² (zero: known exactly). The cup is
    /// triangulated once, by the same two cameras, and its range is what stereo measures worst:
    /// a ball seen to run dead at the measured centre may miss the true one.
    pub cov_mm2: [[f64; 2]; 2],
}

impl CupModel {
    /// A cup whose centre is known exactly.
    pub fn exact(centre_mm: [f64; 2], radius_mm: f64) -> Self {
        CupModel {
            centre_mm,
            radius_mm,
            cov_mm2: [[0.0; 2]; 2],
        }
    }
}

/// Where the ball will stop and whether it drops, from one estimate.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RestPrediction {
    /// When the prediction was made (capture clock, s).
    pub t_s: f64,
    /// Chance the ball drops.
    pub p_holed: f64,
    /// Where the ball is predicted to end, mm: the cup centre when it more likely drops than
    /// not, else where the miss stops ([`predict_monte_carlo`]: the mean of its samples, a
    /// holed one at the cup centre).
    pub rest_mm: [f64; 2],
    /// Covariance of the end point about `rest_mm`, mm².
    pub rest_cov: [[f64; 2]; 2],
    /// Where it stops if it misses, mm.
    pub miss_rest_mm: Option<[f64; 2]>,
}

impl RestPrediction {
    /// Radius (mm) of the circle holding the rest point at about 95 % (2.45 σ of the larger
    /// axis, χ² with 2 degrees of freedom).
    pub fn radius95_mm(&self) -> f64 {
        let [[a, b], [_, d]] = self.rest_cov;
        let tr = a + d;
        let det = a * d - b * b;
        let big = 0.5 * tr + (0.25 * tr * tr - det).max(0.0).sqrt();
        2.45 * big.max(0.0).sqrt()
    }
}

/// Largest speed at which a ball whose line passes `offset_mm` from the cup centre drops: its
/// centre falls a ball radius while crossing the hole's chord (Holmes, "The dynamics of golf
/// ball capture by the hole", 1991; Penner 2002): v_c = 2·√(R² − b²)·√(g / 2r).
pub fn capture_speed_mm_s(offset_mm: f64, cup_radius_mm: f64) -> f64 {
    let b = offset_mm.abs();
    if b >= cup_radius_mm {
        return 0.0;
    }
    2.0 * (cup_radius_mm * cup_radius_mm - b * b).sqrt() * (G_MM_S2 / (2.0 * BALL_RADIUS_MM)).sqrt()
}

/// Roll one model ball to its end: `Some(rest)` where it stops, `None` when it drops.
pub fn roll_out(x: &State, cup: &CupModel, max_s: f64, step_s: f64) -> Option<[f64; 2]> {
    let mut x = *x;
    x[U] = x[U].max(0.0);
    x[M] = x[M].max(1.0);
    x[AR] = x[AR].max(1.0);
    let mut over = false;
    let mut t = 0.0;
    while t < max_s {
        if at_rest(&x) {
            break;
        }
        let before = [x[PX], x[PY]];
        // The pull the filter holds now, over the whole roll-out.
        step(&mut x, &mut NoTangent::<false>, step_s, f64::INFINITY);
        t += step_s;
        let d = (x[PX] - cup.centre_mm[0]).hypot(x[PY] - cup.centre_mm[1]);
        if d < cup.radius_mm {
            if !over {
                over = true;
                let speed = x[VX].hypot(x[VY]);
                if speed == 0.0 {
                    return None;
                }
                // Offset of the ball's line from the cup centre.
                let (dx, dy) = (x[PX] - before[0], x[PY] - before[1]);
                let l = dx.hypot(dy).max(1e-9);
                let (cx, cy) = (cup.centre_mm[0] - before[0], cup.centre_mm[1] - before[1]);
                let b = (dx * cy - dy * cx).abs() / l;
                let vc = capture_speed_mm_s(b, cup.radius_mm);
                if speed <= vc {
                    return None;
                }
                // Lips out: it keeps what the fall it could not complete did not take.
                let k = (speed * speed - vc * vc).sqrt() / speed;
                x[VX] *= k;
                x[VY] *= k;
            }
        } else {
            over = false;
        }
    }
    Some([x[PX], x[PY]])
}

/// How the predictions sample the estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictConfig {
    /// Monte-Carlo samples drawn from the estimate's covariance ([`predict_monte_carlo`]).
    pub samples: usize,
    /// Spread of the sigma points of [`predict`] (κ of the unscented transform): the points
    /// lie √(n + κ) standard deviations out, the mean carries weight κ / (n + κ).
    pub kappa: f64,
    /// Model step of the roll-out, s: the shortest step of [`predict`]'s roll-outs and the
    /// step of [`roll_out`].
    pub step_s: f64,
    /// [`predict`]'s roll-outs step so the ball moves this fraction of the undulations'
    /// correlation length per step (no shorter than `step_s`, no longer than `max_step_s`):
    /// the pull changes with the distance rolled, not with time, so a slow ball takes
    /// longer steps.
    pub step_length_fraction: f64,
    /// Longest step of [`predict`]'s roll-outs, s.
    pub max_step_s: f64,
    /// Longest roll-out, s.
    pub max_s: f64,
}

impl Default for PredictConfig {
    fn default() -> Self {
        PredictConfig {
            samples: 64,
            kappa: 1.0,
            // A step holds the undulations' pull from its middle and steers the friction by
            // the velocity half way through it (both second order in the step), integrates
            // the constant pull exactly and ends exactly where friction stops the ball. At
            // 150 mm (three tenths of the undulations' length) and 0.2 s per step at most,
            // the rest point is within 0.2 mm (median; 0.5 mm p90) and the chance of holing
            // within 0.6 % (p90) of steps ten times finer
            // (`the_roll_outs_steps_barely_move_the_prediction`).
            step_s: 0.02,
            step_length_fraction: 0.3,
            max_step_s: 0.2,
            max_s: 20.0,
        }
    }
}

/// What the prediction assumes about the green beyond what the ball has rolled over. The
/// filter holds the tilt (which carries ahead) and the undulation pull under the ball now,
/// which relaxes as e^(−s/ℓ) over the distance s ahead; the undulations the ball has not yet
/// reached are unknown. Their pull, averaged over the remaining path as the stop and the
/// break average it, has the variance of a mean of the field over that length. Their spread
/// is the filter's prior, updated by the spread of the undulation pull felt along the rolled
/// path (a scaled inverse-χ² update, one degree of freedom per correlation length rolled):
/// on a hilly green the prediction says it is less sure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GreenAhead {
    /// 1 σ per axis of the undulations' pull, mm/s².
    pub undulation_sigma_mm_s2: f64,
    /// Correlation length of the undulations, mm.
    pub length_mm: f64,
}

impl GreenAhead {
    /// Before any roll has been seen: the priors.
    pub fn unseen(cfg: &FilterConfig) -> Self {
        Self::from_felt(cfg, &SlopeFelt::default())
    }

    /// From the undulation pull felt along the rolled path.
    pub fn from_felt(cfg: &FilterConfig, felt: &SlopeFelt) -> Self {
        let ell = cfg.undulation_length_mm.max(1.0);
        let l = felt.length_mm;
        // The felt spread about zero (the undulations' mean is zero), per axis.
        let spread2 = if l > 0.0 {
            (felt.sum_sq / l / 2.0).max(0.0)
        } else {
            0.0
        };
        let n0 = cfg.undulation_prior_lengths.max(0.0);
        let n = l / ell;
        let und2 = if n0 + n > 0.0 {
            (n0 * cfg.undulation_sigma_mm_s2.powi(2) + n * spread2) / (n0 + n)
        } else {
            cfg.undulation_sigma_mm_s2.powi(2)
        };
        GreenAhead {
            undulation_sigma_mm_s2: und2.sqrt(),
            length_mm: ell,
        }
    }

    /// The undulation pull further along for a ball that feels `now` here, where the
    /// correlation with it is `rho` (e^(−s/ℓ) for a point `s` mm on); `xi` is the unknown part
    /// in standard deviations, `share` the fraction of the field's variance that survives
    /// averaging over the remaining path.
    #[inline(always)]
    fn undulation_correlated(&self, now: [f64; 2], rho: f64, xi: [f64; 2], share: f64) -> [f64; 2] {
        if xi == [0.0, 0.0] {
            return [now[0] * rho, now[1] * rho];
        }
        let sd = self.undulation_sigma_mm_s2 * (share * (1.0 - rho * rho)).max(0.0).sqrt();
        [now[0] * rho + xi[0] * sd, now[1] * rho + xi[1] * sd]
    }
}

/// e^(−x) for x ≥ 0, by its Taylor series to the 7th power where x ≤ 1/4 (a relative error
/// below 5·10⁻¹⁰, the first term left out over e^(−1/4); the roll-outs' steps keep x there)
/// and the library's `exp` beyond.
#[inline(always)]
fn exp_neg(x: f64) -> f64 {
    if x > 0.25 || x.is_nan() {
        return (-x).exp();
    }
    let y = -x;
    1.0 + y
        * (1.0
            + y * (1.0 / 2.0
                + y * (1.0 / 6.0
                    + y * (1.0 / 24.0
                        + y * (1.0 / 120.0 + y * (1.0 / 720.0 + y * (1.0 / 5040.0)))))))
}

/// Variance of the mean over a length `l` of a unit-variance field with correlation e^(−s/ℓ),
/// 2(ℓ/l)²(l/ℓ − 1 + e^(−l/ℓ)): 1 for a short stretch, 2ℓ/l for a long one.
fn mean_variance_factor(l: f64, ell: f64) -> f64 {
    if l <= 1e-9 * ell {
        return 1.0;
    }
    let r = l / ell;
    (2.0 * (r - 1.0 + (-r).exp()) / (r * r)).clamp(0.0, 1.0)
}

/// The line through the cup square to the ball's arrival: where a roll-out is scored.
#[derive(Debug, Clone, Copy)]
struct Gate {
    centre: [f64; 2],
    /// Unit direction of arrival.
    u: [f64; 2],
}

impl Gate {
    fn along(&self, p: [f64; 2]) -> f64 {
        (p[0] - self.centre[0]) * self.u[0] + (p[1] - self.centre[1]) * self.u[1]
    }

    fn lateral(&self, p: [f64; 2]) -> f64 {
        (p[0] - self.centre[0]) * self.u[1] - (p[1] - self.centre[1]) * self.u[0]
    }
}

/// One model ball rolled out on the green ahead: past the cup as if it were not there, or,
/// with `lip`, losing at the cup what a ball too fast to drop loses there.
#[derive(Debug, Clone, Copy)]
struct RolledOut {
    /// It came over the hole faster than the capture speed (it lips out or rolls over).
    lipped: bool,
    rest: [f64; 2],
    /// Rolled distance, mm.
    length_mm: f64,
    /// Scored at the gate: (a, b), the distance rolled beyond the gate (negative: how far short
    /// of it the ball stopped) and the lateral offset where it crossed (or stopped).
    at_gate: Option<[f64; 2]>,
    /// For the mean ball: its direction and speed where it came closest to the cup, and the
    /// deceleration there.
    closest: Option<([f64; 2], f64)>,
}

/// `unseen`: the unknown part of the undulations ahead in standard deviations, and the share
/// of their variance that survives averaging over the remaining path.
#[allow(clippy::too_many_arguments)]
fn roll_ahead(
    x: &State,
    ahead: &GreenAhead,
    map: Option<&PullMap>,
    unseen: ([f64; 2], f64),
    gate: Option<&Gate>,
    cup: &CupModel,
    cfg: &PredictConfig,
    lip: bool,
) -> RolledOut {
    let (xi, share) = unseen;
    let mut x = *x;
    x[U] = x[U].max(0.0);
    x[M] = x[M].max(1.0);
    x[AR] = x[AR].max(1.0);
    // Without a map the tilt is held and the undulation felt now fades along the path. With
    // one, the map's pull is taken where the ball is, and what the filter feels here beyond
    // the map's (its error here) fades as the undulation would.
    let felt = [x[SX] + x[WX], x[SY] + x[WY]];
    let mapped = map.and_then(|m| m.at([x[PX], x[PY]]).map(|here| (m, here)));
    let now = match mapped {
        Some((_, here)) => [felt[0] - here[0], felt[1] - here[1]],
        None => [x[WX], x[WY]],
    };
    let mut s = 0.0;
    let mut t = 0.0;
    let mut crossed: Option<(f64, f64)> = None;
    let mut closest = (f64::INFINITY, [0.0, 0.0], 0.0);
    let mut heading = [x[VX], x[VY]];
    let start_along = gate.map(|g| g.along([x[PX], x[PY]]));
    let max_step = cfg.max_step_s.max(cfg.step_s);
    let cup_distance2 = |p: [f64; 2]| {
        let (a, b) = (p[0] - cup.centre_mm[0], p[1] - cup.centre_mm[1]);
        a * a + b * b
    };
    let r2 = cup.radius_mm * cup.radius_mm;
    let mut over = cup_distance2([x[PX], x[PY]]) < r2;
    let mut lipped = false;
    // e^(−s/ℓ) of the distance rolled, kept step by step.
    let mut rho = 1.0;
    let inv_ell = 1.0 / ahead.length_mm;
    while t < cfg.max_s {
        let speed = norm(x[VX], x[VY]);
        let h = if speed > 0.0 {
            (cfg.step_length_fraction * ahead.length_mm / speed).clamp(cfg.step_s, max_step)
        } else {
            cfg.step_s
        };
        // The undulation the step holds is the one half way along it (by the distance the
        // ball would roll at its present speed): the pull varies along the path, and held
        // at the step's middle it is integrated to second order in the step.
        let rho_mid = rho * exp_neg(0.5 * speed * h * inv_ell);
        let w = ahead.undulation_correlated(now, rho_mid, xi, share);
        if let Some((m, here)) = mapped {
            // The map's pull half way along the step (off the map, where it was last read).
            let mid = [x[PX] + 0.5 * x[VX] * h, x[PY] + 0.5 * x[VY] * h];
            let p = m.at(mid).unwrap_or(here);
            x[SX] = p[0];
            x[SY] = p[1];
        }
        x[WX] = w[0];
        x[WY] = w[1];
        if at_rest(&x) {
            break;
        }
        let before = [x[PX], x[PY]];
        step(&mut x, &mut NoTangent::<true>, h, f64::INFINITY);
        t += h;
        let here = [x[PX], x[PY]];
        let ds = norm(here[0] - before[0], here[1] - before[1]);
        s += ds;
        rho *= exp_neg(ds * inv_ell);
        if x[VX] != 0.0 || x[VY] != 0.0 {
            heading = [x[VX], x[VY]];
        }
        let d2 = cup_distance2(here);
        if d2 < closest.0 {
            closest = (d2, heading, x[VX] * x[VX] + x[VY] * x[VY]);
        }
        let on_hole = d2 < r2;
        if on_hole && !over && ds > 0.0 {
            // Over the hole: slower than the capture speed of its line it drops, faster it
            // lips out or rolls over, keeping the speed the fall it could not complete did not
            // take, v_out² = v² − v_c² (Holmes 1991, as the simulator's cup has it).
            let (dx, dy) = ((here[0] - before[0]) / ds, (here[1] - before[1]) / ds);
            let (cx, cy) = (cup.centre_mm[0] - before[0], cup.centre_mm[1] - before[1]);
            let vc = capture_speed_mm_s(dx * cy - dy * cx, cup.radius_mm);
            let v = norm(x[VX], x[VY]);
            if v > vc {
                lipped = true;
                if lip {
                    let k = (v * v - vc * vc).sqrt() / v;
                    x[VX] *= k;
                    x[VY] *= k;
                }
            }
        }
        over = on_hole;
        if let (Some(g), None) = (gate, crossed) {
            let (a0, a1) = (g.along(before), g.along(here));
            if a0 < 0.0 && a1 >= 0.0 {
                let w = if a1 > a0 { -a0 / (a1 - a0) } else { 1.0 };
                let p = [
                    before[0] + w * (here[0] - before[0]),
                    before[1] + w * (here[1] - before[1]),
                ];
                crossed = Some((s - (1.0 - w) * ds, g.lateral(p)));
            }
        }
    }
    let rest = [x[PX], x[PY]];
    let at_gate = gate.and_then(|g| match crossed {
        Some((s_cross, b)) => Some([s - s_cross, b]),
        // Already past the gate when the prediction was made: it can no longer arrive.
        None if start_along.is_some_and(|a| a >= 0.0) => None,
        None => Some([g.along(rest), g.lateral(rest)]),
    });
    let h = heading[0].hypot(heading[1]);
    RolledOut {
        lipped,
        rest,
        length_mm: s,
        at_gate,
        closest: (h > 0.0).then(|| ([heading[0] / h, heading[1] / h], closest.2.sqrt())),
    }
}

/// A model ball scored at the gate as if the cup were not there (the capture region is
/// stated for that roll), and stopped where it would stop if it missed: a ball over the hole
/// too fast to drop is rolled again from the start, losing its speed at the lip.
#[allow(clippy::too_many_arguments)]
fn roll_scored(
    x: &State,
    ahead: &GreenAhead,
    map: Option<&PullMap>,
    xi: [f64; 2],
    share: f64,
    gate: Option<&Gate>,
    cup: &CupModel,
    cfg: &PredictConfig,
) -> RolledOut {
    let absent = roll_ahead(x, ahead, map, (xi, share), gate, cup, cfg, false);
    if !absent.lipped {
        return absent;
    }
    let lipped = roll_ahead(x, ahead, map, (xi, share), None, cup, cfg, true);
    RolledOut {
        rest: lipped.rest,
        ..absent
    }
}

/// The mean pull a ball with state `x` feels at `at` once it has rolled `s` mm: the tilt and
/// the undulation felt now, faded over `s`; or, on a `map` that holds both points, the map's
/// pull at `at` and the filter's pull now beyond the map's, faded.
fn pull_ahead(
    x: &State,
    ahead: &GreenAhead,
    map: Option<&PullMap>,
    at: [f64; 2],
    s: f64,
) -> [f64; 2] {
    let fade = (-s.max(0.0) / ahead.length_mm).exp();
    match map.and_then(|m| Some((m.at([x[PX], x[PY]])?, m.at(at)?))) {
        Some((here, there)) => {
            let felt = pull(x);
            [
                there[0] + (felt[0] - here[0]) * fade,
                there[1] + (felt[1] - here[1]) * fade,
            ]
        }
        None => [x[SX] + x[WX] * fade, x[SY] + x[WY] * fade],
    }
}

/// The slope's pull over part of a green on a square grid, in the frame of the filter's
/// points (the robot's at the stroke), from a green model or a survey: 5/7·g times the grade
/// downhill (the pull the filter's tilt and undulation states hold, [`Estimate::slope_grade`]).
/// Bilinear between nodes; nothing off the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct PullMap {
    /// The node (0, 0), mm.
    pub origin_mm: [f64; 2],
    pub spacing_mm: f64,
    pub nx: usize,
    pub ny: usize,
    /// Pull at node (i, j) at index j·nx + i, mm/s².
    pub pull_mm_s2: Vec<[f64; 2]>,
    /// 1 σ per axis of the map's error ahead, mm/s²: the unknown part of the pull a model
    /// ball on it feels ([`predict_on`]).
    pub sigma_mm_s2: f64,
}

impl PullMap {
    /// The grid of `nx` × `ny` nodes from `origin_mm`, `spacing_mm` apart, with the pull at
    /// each from `pull_at` (node (i, j) at index j·nx + i) and no error (set
    /// [`PullMap::sigma_mm_s2`] for the map's). `None` for an empty or too small
    /// grid, a spacing that is not a positive finite number, or a pull that is not finite.
    pub fn sample(
        origin_mm: [f64; 2],
        spacing_mm: f64,
        nx: usize,
        ny: usize,
        mut pull_at: impl FnMut([f64; 2]) -> [f64; 2],
    ) -> Option<Self> {
        if nx < 2 || ny < 2 || !(spacing_mm > 0.0 && spacing_mm.is_finite()) {
            return None;
        }
        if !(origin_mm[0].is_finite() && origin_mm[1].is_finite()) {
            return None;
        }
        let mut pull_mm_s2 = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                let p = pull_at([
                    origin_mm[0] + i as f64 * spacing_mm,
                    origin_mm[1] + j as f64 * spacing_mm,
                ]);
                if !(p[0].is_finite() && p[1].is_finite()) {
                    return None;
                }
                pull_mm_s2.push(p);
            }
        }
        Some(PullMap {
            origin_mm,
            spacing_mm,
            nx,
            ny,
            pull_mm_s2,
            sigma_mm_s2: 0.0,
        })
    }

    /// The pull at `p`, bilinear between the grid's nodes; `None` off the grid (and on a grid
    /// of fewer than two nodes a side, or with fewer pulls than nodes).
    pub fn at(&self, p: [f64; 2]) -> Option<[f64; 2]> {
        if self.nx < 2 || self.ny < 2 {
            return None;
        }
        let u = (p[0] - self.origin_mm[0]) / self.spacing_mm;
        let v = (p[1] - self.origin_mm[1]) / self.spacing_mm;
        let (mx, my) = ((self.nx - 1) as f64, (self.ny - 1) as f64);
        if !(u >= 0.0 && v >= 0.0 && u <= mx && v <= my) {
            return None;
        }
        let (i, j) = ((u as usize).min(self.nx - 2), (v as usize).min(self.ny - 2));
        let (fu, fv) = (u - i as f64, v - j as f64);
        let node = |i: usize, j: usize| self.pull_mm_s2.get(j * self.nx + i).copied();
        let (a, b, c, d) = (
            node(i, j)?,
            node(i + 1, j)?,
            node(i, j + 1)?,
            node(i + 1, j + 1)?,
        );
        let mix = |k: usize| {
            (a[k] * (1.0 - fu) + b[k] * fu) * (1.0 - fv) + (c[k] * (1.0 - fu) + d[k] * fu) * fv
        };
        Some([mix(0), mix(1)])
    }
}

/// The states a sigma point moves: everything the roll-out reads (not the height).
const SIGMA_STATES: [usize; 11] = [PX, PY, VX, VY, U, M, AR, SX, SY, WX, WY];

/// Predict the rest point and the chance of holing from `est` on the green `ahead`, by an
/// unscented transform: 2n + 1 model balls (n = 11 states the roll-out reads and the 2 unknown
/// pulls of the green ahead) at the mean and √(n + κ) standard deviations either side of it
/// along each axis of the covariance, scored at the cup as if it were not there and stopped
/// where a miss stops (a ball too fast over the hole losing its speed at the lip). Their rest
/// points give the mean and covariance of where the ball would stop. The chance of holing is that Gaussian's weight over the capture region at the cup: scored where each ball
/// crosses the line through the cup square to its arrival, a ball drops when its line passes
/// within the cup's radius R of the centre (offset b) and it reaches the hole's edge slower
/// than the capture speed v_c(b) ([`capture_speed_mm_s`]), that is when the distance it would
/// roll beyond the line lies between −√(R² − b²) and v_c(b)²/2A − √(R² − b²), A the
/// deceleration there, with the measured cup's covariance ([`CupModel::cov_mm2`]) added to
/// the balls' spread at the line. Deterministic and without random draws.
pub fn predict(
    est: &Estimate,
    ahead: &GreenAhead,
    cup: &CupModel,
    cfg: &PredictConfig,
) -> RestPrediction {
    predict_on(est, ahead, None, cup, cfg)
}

/// [`predict`] on a green whose slopes ahead are known from elsewhere as a map of their pull
/// (a green model learned from earlier putts): each model ball feels the map's pull where it
/// is, and the filter's pull here beyond the map's (the map's error here, or the filter's)
/// fades along the path as the undulations' would, with the undulations' unknown part ahead
/// as before. Off the map, or without one, it is [`predict`].
pub fn predict_on(
    est: &Estimate,
    ahead: &GreenAhead,
    map: Option<&PullMap>,
    cup: &CupModel,
    cfg: &PredictConfig,
) -> RestPrediction {
    // On a map that holds the ball, the unknown part of the pull ahead is the map's error.
    let on_map;
    let ahead = match map.filter(|m| m.at([est.x[PX], est.x[PY]]).is_some()) {
        Some(m) => {
            on_map = GreenAhead {
                undulation_sigma_mm_s2: m.sigma_mm_s2.max(0.0),
                ..*ahead
            };
            &on_map
        }
        None => ahead,
    };
    const NS: usize = SIGMA_STATES.len();
    const NA: usize = NS + 2;
    let sub = SMatrix::<f64, NS, NS>::from_fn(|i, j| est.p[(SIGMA_STATES[i], SIGMA_STATES[j])]);
    let l = cholesky_jittered_sub(&sub);
    let n = NA as f64;
    let kappa = cfg.kappa.max(0.0);
    let spread = (n + kappa).sqrt();
    let w0 = kappa / (n + kappa);
    let wi = 0.5 / (n + kappa);

    // The mean ball first: where it goes sets the gate and the averaging of the undulations.
    let mean = roll_ahead(&est.x, ahead, map, ([0.0, 0.0], 1.0), None, cup, cfg, false);
    let share = mean_variance_factor(mean.length_mm, ahead.length_mm);
    let gate = mean.closest.map(|(u, _)| Gate {
        centre: cup.centre_mm,
        u,
    });
    let mean = roll_scored(
        &est.x,
        ahead,
        map,
        [0.0, 0.0],
        share,
        gate.as_ref(),
        cup,
        cfg,
    );
    let mut outs: Vec<(f64, RolledOut)> = Vec::with_capacity(2 * NA + 1);
    outs.push((w0, mean));
    for k in 0..NA {
        for sign in [1.0, -1.0] {
            let mut x = est.x;
            let mut xi = [0.0, 0.0];
            if k < NS {
                for (i, &si) in SIGMA_STATES.iter().enumerate() {
                    x[si] += sign * spread * l[(i, k)];
                }
            } else {
                xi[k - NS] = sign * spread;
            }
            outs.push((
                wi,
                roll_scored(&x, ahead, map, xi, share, gate.as_ref(), cup, cfg),
            ));
        }
    }
    let wsum: f64 = outs.iter().map(|o| o.0).sum();
    // The rest point is the mean ball's: where the stop depends on the speed squared over
    // the deceleration, the points far out on either side do not balance, and their weighted
    // mean runs long. Their spread about it is the uncertainty (with that imbalance in it).
    let mu = mean.rest;
    let mut cov = [[0.0; 2]; 2];
    for (w, o) in &outs {
        let d = [o.rest[0] - mu[0], o.rest[1] - mu[1]];
        for i in 0..2 {
            for j in 0..2 {
                cov[i][j] += w * d[i] * d[j] / wsum;
            }
        }
    }
    let p_holed = match (&gate, mean.closest) {
        (Some(_), Some((u, _))) if outs.iter().all(|(_, o)| o.at_gate.is_some()) => {
            // The deceleration beyond the cup: rolling resistance less the pull along the line.
            let pull = pull_ahead(&est.x, ahead, map, cup.centre_mm, mean.length_mm);
            let a_dec = (est.x[AR] - pull[0] * u[0] - pull[1] * u[1])
                .max(0.2 * est.x[AR])
                .max(1.0);
            let pts: Vec<(f64, [f64; 2])> = outs
                .iter()
                .filter_map(|(w, o)| o.at_gate.map(|g| (*w, g)))
                .collect();
            // The cup's own uncertainty, in the gate's axes (along the arrival, across it):
            // where the ball crosses relative to the true centre spreads by it too.
            let g = Gate {
                centre: cup.centre_mm,
                u,
            };
            let c = cup.cov_mm2;
            let quad = |e: [f64; 2], f: [f64; 2]| {
                e[0] * (c[0][0] * f[0] + c[0][1] * f[1]) + e[1] * (c[1][0] * f[0] + c[1][1] * f[1])
            };
            let (ea, eb) = ([g.u[0], g.u[1]], [g.u[1], -g.u[0]]);
            let cup_ab = [quad(ea, ea), quad(ea, eb), quad(eb, eb)];
            capture_chance(&pts, wsum, cup.radius_mm, a_dec, cup_ab)
        }
        _ => 0.0,
    };
    // The likelier outcome is the prediction: in the cup, or where the miss stops. Its
    // covariance is the mixture's second moment about that point.
    let rest_mm = if p_holed >= 0.5 { cup.centre_mm } else { mu };
    let dm = [mu[0] - rest_mm[0], mu[1] - rest_mm[1]];
    let dc = [cup.centre_mm[0] - rest_mm[0], cup.centre_mm[1] - rest_mm[1]];
    let mut rest_cov = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            // A holed ball ends at the true centre: the measured one give or take its error.
            rest_cov[i][j] = (1.0 - p_holed) * (cov[i][j] + dm[i] * dm[j])
                + p_holed * (dc[i] * dc[j] + cup.cov_mm2[i][j]);
        }
    }
    RestPrediction {
        t_s: est.t_s,
        p_holed,
        rest_mm,
        rest_cov,
        miss_rest_mm: (p_holed < 1.0).then_some(mu),
    }
}

/// The weight of the Gaussian through the weighted gate scores `pts` ((a, b) per ball) over
/// the capture region of a cup of radius `r`, for a ball slowing at `a_dec` beyond it.
fn capture_chance(pts: &[(f64, [f64; 2])], wsum: f64, r: f64, a_dec: f64, cup_ab: [f64; 3]) -> f64 {
    let m = [
        pts.iter().map(|(w, p)| w * p[0]).sum::<f64>() / wsum,
        pts.iter().map(|(w, p)| w * p[1]).sum::<f64>() / wsum,
    ];
    // The balls' spread and the cup's: the offset from the true centre is their difference.
    let (mut saa, mut sab, mut sbb) = (cup_ab[0], cup_ab[1], cup_ab[2]);
    for (w, p) in pts {
        let (da, db) = (p[0] - m[0], p[1] - m[1]);
        saa += w * da * da / wsum;
        sab += w * da * db / wsum;
        sbb += w * db * db / wsum;
    }
    // Floors: a millimetre of spread keeps the conditional distributions proper.
    let sb = sbb.max(1.0).sqrt();
    let k = if sbb > 1.0 { sab / sbb } else { 0.0 };
    let sa_b = (saa - k * sab).max(1.0).sqrt();
    const BINS: usize = 64;
    let db = 2.0 * r / BINS as f64;
    let mut p = 0.0;
    for i in 0..BINS {
        let b0 = -r + i as f64 * db;
        let b = b0 + 0.5 * db;
        let wb = normal_cdf((b0 + db - m[1]) / sb) - normal_cdf((b0 - m[1]) / sb);
        if wb <= 0.0 {
            continue;
        }
        let half = (r * r - b * b).max(0.0).sqrt();
        let vc = capture_speed_mm_s(b, r);
        let lo = -half;
        let hi = vc * vc / (2.0 * a_dec) - half;
        let ma = m[0] + k * (b - m[1]);
        p += wb * (normal_cdf((hi - ma) / sa_b) - normal_cdf((lo - ma) / sa_b)).max(0.0);
    }
    p.clamp(0.0, 1.0)
}

/// Standard normal distribution function, from erf by Abramowitz & Stegun 7.1.26 (absolute
/// error below 1.5·10⁻⁷).
fn normal_cdf(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    if z >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

fn cholesky_jittered_sub<const D: usize>(p: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
    let scale = (0..D)
        .map(|i| p[(i, i)].abs())
        .fold(0.0, f64::max)
        .max(1e-12);
    let mut jitter = 0.0;
    for _ in 0..8 {
        let m = p + SMatrix::<f64, D, D>::identity() * jitter;
        if let Some(c) = m.cholesky() {
            return c.l();
        }
        jitter = if jitter == 0.0 {
            1e-12 * scale
        } else {
            jitter * 100.0
        };
    }
    // Not positive even with jitter: the diagonal alone.
    SMatrix::<f64, D, D>::from_diagonal(&p.diagonal().map(|d| d.max(0.0).sqrt()))
}

/// The reference prediction: the rest point and the chance of holing from `est`, by rolling
/// out `samples` model balls drawn from its covariance (the mean first), each on the slope the
/// filter holds now, and through the cup. Deterministic: the draws are seeded from `seed`.
/// [`predict`] is what the tracker uses; this one stays to measure it against.
pub fn predict_monte_carlo(
    est: &Estimate,
    cup: &CupModel,
    cfg: &PredictConfig,
    seed: u64,
) -> RestPrediction {
    let l = cholesky_jittered(&est.p);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = cfg.samples.max(1);
    let mut rests = Vec::with_capacity(n);
    let mut holed = 0usize;
    for k in 0..n {
        let x = if k == 0 {
            est.x
        } else {
            let z = State::from_fn(|_, _| normal(&mut rng));
            est.x + l * z
        };
        match roll_out(&x, cup, cfg.max_s, cfg.step_s) {
            Some(r) => rests.push(r),
            None => {
                holed += 1;
            }
        }
    }
    let miss_rest_mm = (!rests.is_empty()).then(|| {
        let k = rests.len() as f64;
        [
            rests.iter().map(|r| r[0]).sum::<f64>() / k,
            rests.iter().map(|r| r[1]).sum::<f64>() / k,
        ]
    });
    let all: Vec<[f64; 2]> = rests
        .iter()
        .copied()
        .chain(std::iter::repeat_n(cup.centre_mm, holed))
        .collect();
    let k = all.len() as f64;
    let mean = [
        all.iter().map(|r| r[0]).sum::<f64>() / k,
        all.iter().map(|r| r[1]).sum::<f64>() / k,
    ];
    let mut cov = [[0.0; 2]; 2];
    for r in &all {
        let d = [r[0] - mean[0], r[1] - mean[1]];
        for i in 0..2 {
            for j in 0..2 {
                cov[i][j] += d[i] * d[j] / k;
            }
        }
    }
    RestPrediction {
        t_s: est.t_s,
        p_holed: holed as f64 / n as f64,
        rest_mm: mean,
        rest_cov: cov,
        miss_rest_mm,
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller.
    let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn cholesky_jittered(p: &Cov) -> Cov {
    let mut jitter = 0.0;
    for _ in 0..8 {
        let m = p + Cov::identity() * jitter;
        if let Some(c) = m.cholesky() {
            return c.l();
        }
        jitter = if jitter == 0.0 { 1e-6 } else { jitter * 100.0 };
    }
    // Not positive even with jitter: sample the diagonal alone.
    Cov::from_diagonal(&p.diagonal().map(|d| d.max(0.0).sqrt()))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;
