//! Vehicle models driven by timed controls (speed and turn rate or steering angle held for `dt`
//! seconds), with continuous-time noise (documented on [`SteerNoise`]).

use nalgebra::{Matrix2, Matrix3, Matrix3x2};
use rand::Rng;

use super::geometry::{randn, wrap_angle, wrap_lanes};
use super::motion::{map_control_noise, MotionModel};
use super::pose::Pose;
use super::trig;

/// A control held for a duration: what a time-ordered stream of controls needs to be cut into
/// steps (see [`crate::ZeroOrderHold`]).
pub trait TimedControl: Clone {
    /// The duration, s.
    fn dt(&self) -> f64;
    /// The same control held for `dt` seconds.
    fn with_dt(&self, dt: f64) -> Self;
}

/// The std of one step's noise for density `sigma` and speed term `per_speed·|v|` over `dt`.
fn step_std(sigma: f64, per_speed: f64, v: f64, dt: f64) -> f64 {
    if dt > 0.0 {
        ((sigma * sigma + (per_speed * v).powi(2)) / dt).sqrt()
    } else {
        0.0
    }
}

/// A speed and turn-rate control held for `dt` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityControl {
    /// Forward speed, m/s.
    pub v: f64,
    /// Turn rate, rad/s.
    pub omega: f64,
    /// Duration, s.
    pub dt: f64,
}

impl TimedControl for VelocityControl {
    fn dt(&self) -> f64 {
        self.dt
    }
    fn with_dt(&self, dt: f64) -> Self {
        Self { dt, ..*self }
    }
}

/// The unicycle of the PythonRobotics example: `x += dt·v·cos θ`, `y += dt·v·sin θ`,
/// `θ += dt·ω` (the old heading moves the position), continuous noise on `(v, ω)` (the
/// same noise model as [`SteerNoise`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Unicycle {
    /// Speed noise density σ_v, m/s·√s.
    pub sigma_v: f64,
    /// Turn-rate noise density σ_ω, rad/s·√s.
    pub sigma_omega: f64,
    /// Speed noise density per unit speed, √s (0: none).
    pub sigma_v_per_speed: f64,
    /// Turn-rate noise density per unit speed, rad/m·√s (0: none).
    pub sigma_omega_per_speed: f64,
}

impl Unicycle {
    /// A unicycle with noise densities `sigma_v` (m/s·√s) and `sigma_omega` (rad/s·√s) and no
    /// speed-proportional terms.
    pub const fn new(sigma_v: f64, sigma_omega: f64) -> Self {
        Self {
            sigma_v,
            sigma_omega,
            sigma_v_per_speed: 0.0,
            sigma_omega_per_speed: 0.0,
        }
    }

    /// The per-step stds of `(v, ω)` for control `u`.
    pub fn control_std(&self, u: &VelocityControl) -> (f64, f64) {
        (
            step_std(self.sigma_v, self.sigma_v_per_speed, u.v, u.dt),
            step_std(self.sigma_omega, self.sigma_omega_per_speed, u.v, u.dt),
        )
    }

    /// `∂h/∂u` given the heading's sine and cosine.
    fn jacobian_control_at((s, c): (f64, f64), u: &VelocityControl) -> Matrix3x2<f64> {
        Matrix3x2::new(u.dt * c, 0.0, u.dt * s, 0.0, 0.0, u.dt)
    }

    /// `∂h/∂s` given the heading's sine and cosine.
    fn jacobian_pose_at((s, c): (f64, f64), u: &VelocityControl) -> Matrix3<f64> {
        heading_jacobian((-u.dt * u.v * s, u.dt * u.v * c))
    }

    /// `V·M·Vᵀ` given the heading's sine and cosine and `M`, the control noise's covariance.
    fn process_noise_at(sc: (f64, f64), u: &VelocityControl, m: &Matrix2<f64>) -> Matrix3<f64> {
        map_control_noise(&Self::jacobian_control_at(sc, u), m)
    }

    /// The control noise's covariance `M = diag(σ_v², σ_ω²)` of one step.
    fn control_covariance(&self, u: &VelocityControl) -> Matrix2<f64> {
        let (sv, sw) = self.control_std(u);
        Matrix2::new(sv * sv, 0.0, 0.0, sw * sw)
    }

    /// The successor of `pose` under `u`, given the heading's sine and cosine.
    #[inline]
    fn moved(pose: &Pose, u: &VelocityControl, (s, c): (f64, f64)) -> Pose {
        Pose::new(
            pose.x + u.dt * c * u.v,
            pose.y + u.dt * s * u.v,
            wrap_angle(pose.theta + u.dt * u.omega),
        )
    }
}

/// `u` with Gaussian noise of stds `(sv, sw)` on its speed and turn rate (drawn in that order).
fn draw_velocity<R: Rng + ?Sized>(
    u: &VelocityControl,
    (sv, sw): (f64, f64),
    rng: &mut R,
) -> VelocityControl {
    VelocityControl {
        v: u.v + sv * randn(rng),
        omega: u.omega + sw * randn(rng),
        dt: u.dt,
    }
}

impl MotionModel for Unicycle {
    type Control = VelocityControl;

    fn predict(&self, pose: &Pose, u: &VelocityControl) -> Pose {
        Self::moved(pose, u, trig::sin_cos(pose.theta))
    }

    fn sample<R: Rng + ?Sized>(&self, pose: &Pose, u: &VelocityControl, rng: &mut R) -> Pose {
        self.predict(pose, &draw_velocity(u, self.control_std(u), rng))
    }

    fn sample_each<'a, R: Rng + ?Sized>(
        &self,
        poses: impl Iterator<Item = &'a mut Pose>,
        u: &VelocityControl,
        rng: &mut R,
    ) {
        let std = self.control_std(u);
        for mut group in trig::lanes(poses) {
            let headings = group
                .each_ref()
                .map(|p| p.as_ref().map_or(0.0, |p| p.theta));
            let (s, c) = trig::sin_cos_lanes(headings);
            for (i, p) in group.iter_mut().enumerate() {
                if let Some(p) = p {
                    **p = Self::moved(p, &draw_velocity(u, std, rng), (s[i], c[i]));
                }
            }
        }
    }

    /// The three calls' results with the control's noise once per step, libm's sine and
    /// cosine of each heading once for both Jacobians, and the engine's for the moves in lanes
    /// (what `predict` takes): the same operations, so the same bits.
    fn propagate_each<'a>(
        &self,
        items: impl Iterator<Item = (&'a mut Pose, &'a mut Matrix3<f64>)>,
        u: &VelocityControl,
    ) {
        let m = self.control_covariance(u);
        each_with_heading(items, |pose, cov, sc| {
            let libm = pose.theta.sin_cos();
            let f = Self::jacobian_pose_at(libm, u);
            *cov = f * *cov * f.transpose() + Self::process_noise_at(libm, u, &m);
            *pose = Self::moved(pose, u, sc);
        });
    }

    fn jacobian_pose(&self, pose: &Pose, u: &VelocityControl) -> Matrix3<f64> {
        Self::jacobian_pose_at(pose.theta.sin_cos(), u)
    }

    fn process_noise(&self, pose: &Pose, u: &VelocityControl) -> Matrix3<f64> {
        Self::process_noise_at(pose.theta.sin_cos(), u, &self.control_covariance(u))
    }
}

/// A speed and steering-angle control held for `dt` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteerControl {
    /// Speed, m/s.
    pub v: f64,
    /// Steering angle, rad.
    pub steer: f64,
    /// Duration, s.
    pub dt: f64,
}

impl TimedControl for SteerControl {
    fn dt(&self) -> f64 {
        self.dt
    }
    fn with_dt(&self, dt: f64) -> Self {
        Self { dt, ..*self }
    }
}

/// Continuous noise on a speed and steering-angle control; [`Unicycle`] has the same on a speed and
/// turn-rate control.
///
/// The noise on each control component is white noise of density `σ` (the speed's in m/s·√s,
/// the turn rate's in rad/s·√s, the steering angle's in rad·√s), optionally growing with the
/// speed `|v|`: the density is `√(σ² + (k·|v|)²)` with `k` in √s (speed), rad/m·√s (turn
/// rate) or rad·s/m·√s (steering). Over a step of `dt` seconds the control held for that step
/// gets Gaussian noise of std
///
/// ```text
/// std = √((σ² + (k·|v|)²) / dt)
/// ```
///
/// so the spread of the integrated speed (and of the heading) after `T` seconds is `σ·√T` however
/// `T` is cut into steps: 1 step of 1 s and 100 steps of 0.01 s give the same spread. A step with
/// `dt ≤ 0` does not move and adds no noise. To reuse a per-step std `s` that was tuned for a
/// fixed step `dt`, take `σ = s·√dt`.
///
/// The bicycle's and the Ackermann car's heading rate multiplies speed and steering, so there the
/// heading spread also grows with finer cuts by the factor `E[v²]/v² = 1 + σ_v²/(v²·dt)`: small
/// while the speed noise is small beside the speed.
///
/// The discrete models are first order in `dt` (the position moves along the old heading), so the
/// spread *across* the track, which comes from heading noise accumulated during the motion,
/// converges as the steps shrink rather than being the same for every cut.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SteerNoise {
    /// Speed noise density σ_v, m/s·√s.
    pub sigma_v: f64,
    /// Steering noise density σ_g, rad·√s.
    pub sigma_steer: f64,
    /// Speed noise density per unit speed, √s (0: none).
    pub sigma_v_per_speed: f64,
    /// Steering noise density per unit speed, rad·s/m·√s (0: none).
    pub sigma_steer_per_speed: f64,
}

impl SteerNoise {
    /// Densities `sigma_v` (m/s·√s) and `sigma_steer` (rad·√s), no speed-proportional terms.
    pub const fn new(sigma_v: f64, sigma_steer: f64) -> Self {
        Self {
            sigma_v,
            sigma_steer,
            sigma_v_per_speed: 0.0,
            sigma_steer_per_speed: 0.0,
        }
    }

    /// The per-step stds of `(v, steer)` for control `u`.
    pub fn control_std(&self, u: &SteerControl) -> (f64, f64) {
        (
            step_std(self.sigma_v, self.sigma_v_per_speed, u.v, u.dt),
            step_std(self.sigma_steer, self.sigma_steer_per_speed, u.v, u.dt),
        )
    }

    /// `u` with Gaussian noise of stds `(sv, sg)` on its speed and steering (drawn in that
    /// order); `(sv, sg)` is [`control_std`](Self::control_std) of `u`, computed once per control.
    fn draw<R: Rng + ?Sized>(u: &SteerControl, (sv, sg): (f64, f64), rng: &mut R) -> SteerControl {
        SteerControl {
            v: u.v + sv * randn(rng),
            steer: u.steer + sg * randn(rng),
            dt: u.dt,
        }
    }

    /// Moves every pose of `poses` to `predict`'s successor under its own control drawn around
    /// `u` (the draws of [`draw`](Self::draw) in order, the stds computed once).
    fn sample_each<'a, R: Rng + ?Sized>(
        &self,
        poses: impl Iterator<Item = &'a mut Pose>,
        u: &SteerControl,
        rng: &mut R,
        predict: impl Fn(&Pose, &SteerControl) -> Pose,
    ) {
        let std = self.control_std(u);
        for p in poses {
            *p = predict(p, &SteerNoise::draw(u, std, rng));
        }
    }

    fn covariance(&self, u: &SteerControl) -> Matrix2<f64> {
        let (sv, sg) = self.control_std(u);
        Matrix2::new(sv * sv, 0.0, 0.0, sg * sg)
    }
}

/// The bicycle model of Tim Bailey's simulator: `x += v·dt·cos(g + θ)`, `y += v·dt·sin(g + θ)`,
/// `θ += v·dt·sin(g)/WB`, continuous noise on `(v, g)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bicycle {
    /// Wheel base, m.
    pub wheel_base: f64,
    /// The control noise.
    pub noise: SteerNoise,
}

impl Bicycle {
    fn jacobian_control(&self, pose: &Pose, u: &SteerControl) -> Matrix3x2<f64> {
        let (s, c) = (u.steer + pose.theta).sin_cos();
        let (sg, cg) = u.steer.sin_cos();
        Matrix3x2::new(
            u.dt * c,
            -u.v * u.dt * s,
            u.dt * s,
            u.v * u.dt * c,
            u.dt * sg / self.wheel_base,
            u.v * u.dt * cg / self.wheel_base,
        )
    }

    /// The successor of `pose` under `u`, given the sine and cosine of the course `g + θ` and
    /// the sine of the steering angle `g`.
    #[inline]
    fn moved(&self, pose: &Pose, u: &SteerControl, (s, c): (f64, f64), sin_steer: f64) -> Pose {
        Pose::new(
            pose.x + u.v * u.dt * c,
            pose.y + u.v * u.dt * s,
            wrap_angle(pose.theta + u.v * u.dt * sin_steer / self.wheel_base),
        )
    }
}

impl MotionModel for Bicycle {
    type Control = SteerControl;

    fn predict(&self, pose: &Pose, u: &SteerControl) -> Pose {
        let sin_steer = trig::sin_cos(u.steer).0;
        self.moved(pose, u, trig::sin_cos(u.steer + pose.theta), sin_steer)
    }

    fn sample<R: Rng + ?Sized>(&self, pose: &Pose, u: &SteerControl, rng: &mut R) -> Pose {
        self.predict(pose, &SteerNoise::draw(u, self.noise.control_std(u), rng))
    }

    fn sample_each<'a, R: Rng + ?Sized>(
        &self,
        poses: impl Iterator<Item = &'a mut Pose>,
        u: &SteerControl,
        rng: &mut R,
    ) {
        const N: usize = trig::LANES;
        let std = self.noise.control_std(u);
        for mut group in trig::lanes(poses) {
            let ([mut x, mut y, mut theta], mut v, mut steer) =
                ([[0.0; N]; 3], [u.v; N], [u.steer; N]);
            for (i, p) in group.iter().enumerate() {
                if let Some(p) = p {
                    let drawn = SteerNoise::draw(u, std, rng);
                    (x[i], y[i], theta[i]) = (p.x, p.y, p.theta);
                    (v[i], steer[i]) = (drawn.v, drawn.steer);
                }
            }
            let (s, c) = trig::sin_cos_lanes(std::array::from_fn(|i| steer[i] + theta[i]));
            let sin_steer = trig::sin_lanes(steer);
            let travel: [f64; N] = std::array::from_fn(|i| v[i] * u.dt);
            let heading: [f64; N] = wrap_lanes(std::array::from_fn(|i| {
                theta[i] + travel[i] * sin_steer[i] / self.wheel_base
            }));
            for (i, p) in group.iter_mut().enumerate() {
                if let Some(p) = p {
                    **p = Pose::new(x[i] + travel[i] * c[i], y[i] + travel[i] * s[i], heading[i]);
                }
            }
        }
    }

    fn jacobian_pose(&self, pose: &Pose, u: &SteerControl) -> Matrix3<f64> {
        let (s, c) = (u.steer + pose.theta).sin_cos();
        heading_jacobian((-u.v * u.dt * s, u.v * u.dt * c))
    }

    fn process_noise(&self, pose: &Pose, u: &SteerControl) -> Matrix3<f64> {
        map_control_noise(&self.jacobian_control(pose, u), &self.noise.covariance(u))
    }
}

/// Guivant and Nebot's Ackermann model of the Victoria Park car. The pose is the *laser's*
/// position and the vehicle heading; the control is the rear-left wheel's encoder speed and the
/// steering angle. With `v_c = v_e / (1 − tan(α)·H/L)`:
/// `x += dt·(v_c cos φ − v_c/L·tan α·(a sin φ + b cos φ))`,
/// `y += dt·(v_c sin φ + v_c/L·tan α·(a cos φ − b sin φ))`, `φ += dt·v_c/L·tan α`;
/// continuous noise on `(v_e, α)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ackermann {
    /// Rear-to-front axle distance L, m.
    pub l: f64,
    /// Encoder wheel offset from the centre line H, m.
    pub h: f64,
    /// Laser ahead of the rear axle a, m.
    pub a: f64,
    /// Laser to the side b, m.
    pub b: f64,
    /// The control noise.
    pub noise: SteerNoise,
}

impl Ackermann {
    /// The Victoria Park car (L = 2.83, H = 0.76, a = 3.78, b = 0.50) with the given noise.
    pub fn victoria_park(noise: SteerNoise) -> Self {
        Self {
            l: 2.83,
            h: 0.76,
            a: 3.78,
            b: 0.50,
            noise,
        }
    }

    /// The speed `v_c` and heading rate per unit time `k` of speed `v` and steering `steer`.
    fn rates(&self, v: f64, steer: f64) -> (f64, f64) {
        let tan_a = steer.tan();
        let vc = v / (1.0 - tan_a * self.h / self.l);
        (vc, vc / self.l * tan_a)
    }

    /// The derivatives of the [`rates`](Self::rates) `(v_c, k)` by speed and steering:
    /// `[[∂v_c/∂v, ∂v_c/∂α], [∂k/∂v, ∂k/∂α]]`.
    fn rates_jacobian(&self, v: f64, steer: f64) -> Matrix2<f64> {
        let tan_a = steer.tan();
        let sec2 = 1.0 + tan_a * tan_a;
        let d = 1.0 - tan_a * self.h / self.l;
        let (vc_v, vc) = (1.0 / d, v / d);
        let vc_s = vc / d * self.h / self.l * sec2;
        Matrix2::new(
            vc_v,
            vc_s,
            vc_v * tan_a / self.l,
            (vc_s * tan_a + vc * sec2) / self.l,
        )
    }

    /// The control noise of `u` carried to the rates: `N = J·M·Jᵀ`, `J` the
    /// [`rates_jacobian`](Self::rates_jacobian) and `M` the noise's covariance (once per
    /// control: it does not depend on the pose).
    fn rate_noise(&self, u: &SteerControl) -> Matrix2<f64> {
        let j = self.rates_jacobian(u.v, u.steer);
        j * self.noise.covariance(u) * j.transpose()
    }

    /// The process noise `V·M·Vᵀ` with `V = ∂h/∂u = dt·G·J`: `G = ∂h/∂(v_c, k) / dt` (rows
    /// `(cos φ, −(a sin φ + b cos φ))`, `(sin φ, a cos φ − b sin φ)`, `(0, 1)`), so
    /// `dt²·G·N·Gᵀ` with `N` the [`rate_noise`](Self::rate_noise).
    fn process_noise_with(&self, (s, c): (f64, f64), n: &Matrix2<f64>, dt: f64) -> Matrix3<f64> {
        let g = [
            (c, -(self.a * s + self.b * c)),
            (s, self.a * c - self.b * s),
        ];
        let (n00, n01, n11) = (n[(0, 0)], n[(0, 1)], n[(1, 1)]);
        // The rows of G·N; the third is N's second row.
        let gn = g.map(|(g0, g1)| (g0 * n00 + g1 * n01, g0 * n01 + g1 * n11));
        let dot = |(a0, a1): (f64, f64), (b0, b1): (f64, f64)| a0 * b0 + a1 * b1;
        let dt2 = dt * dt;
        let (q01, q02, q12) = (dot(gn[0], g[1]), gn[0].1, gn[1].1);
        Matrix3::new(
            dot(gn[0], g[0]),
            q01,
            q02,
            q01,
            dot(gn[1], g[1]),
            q12,
            q02,
            q12,
            n11,
        ) * dt2
    }

    /// The successor of `pose` (the heading wrapped), given the heading's sine and cosine and
    /// the control's [`rates`](Self::rates).
    fn moved(&self, pose: &Pose, (s, c): (f64, f64), (vc, k): (f64, f64), dt: f64) -> Pose {
        Pose::new(
            pose.x + dt * (vc * c - k * (self.a * s + self.b * c)),
            pose.y + dt * (vc * s + k * (self.a * c - self.b * s)),
            wrap_angle(pose.theta + dt * k),
        )
    }

    /// The heading column of the pose Jacobian, `(∂x/∂φ, ∂y/∂φ)` (the rest is the identity).
    fn heading_column(&self, (s, c): (f64, f64), (vc, k): (f64, f64), dt: f64) -> (f64, f64) {
        (
            dt * (-vc * s - k * (self.a * c - self.b * s)),
            dt * (vc * c + k * (-self.a * s - self.b * c)),
        )
    }
}

/// Calls `f` with each pose, its covariance and the engine's sine and cosine of its heading
/// ([`trig::sin_cos`]'s bits), taken four poses at a time.
#[inline(always)]
fn each_with_heading<'a>(
    items: impl Iterator<Item = (&'a mut Pose, &'a mut Matrix3<f64>)>,
    mut f: impl FnMut(&mut Pose, &mut Matrix3<f64>, (f64, f64)),
) {
    for mut group in trig::lanes(items) {
        let headings = group
            .each_ref()
            .map(|item| item.as_ref().map_or(0.0, |(p, _)| p.theta));
        let (s, c) = trig::sin_cos_lanes(headings);
        for (k, item) in group.iter_mut().enumerate() {
            if let Some((pose, cov)) = item {
                f(pose, cov, (s[k], c[k]));
            }
        }
    }
}

/// A pose Jacobian that is the identity but for its heading column `(f0, f1, 1)`.
fn heading_jacobian((f0, f1): (f64, f64)) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, f0, 0.0, 1.0, f1, 0.0, 0.0, 1.0)
}

/// `F·P·Fᵀ` for a pose Jacobian `F` that is the identity but for its heading column
/// `(f0, f1, 1)`, `P` symmetric (its upper triangle read): `P`'s first two rows and columns gain
/// the heading's terms.
fn through_heading(p: &Matrix3<f64>, (f0, f1): (f64, f64)) -> Matrix3<f64> {
    let (p02, p12, p22) = (p[(0, 2)], p[(1, 2)], p[(2, 2)]);
    let (a02, a12) = (p02 + f0 * p22, p12 + f1 * p22);
    let a00 = p[(0, 0)] + f0 * p02 + f0 * a02;
    let a01 = p[(0, 1)] + f0 * p12 + f1 * a02;
    let a11 = p[(1, 1)] + f1 * p12 + f1 * a12;
    Matrix3::new(a00, a01, a02, a01, a11, a12, a02, a12, p22)
}

impl MotionModel for Ackermann {
    type Control = SteerControl;

    fn predict(&self, pose: &Pose, u: &SteerControl) -> Pose {
        self.moved(
            pose,
            trig::sin_cos(pose.theta),
            self.rates(u.v, u.steer),
            u.dt,
        )
    }

    fn sample<R: Rng + ?Sized>(&self, pose: &Pose, u: &SteerControl, rng: &mut R) -> Pose {
        self.predict(pose, &SteerNoise::draw(u, self.noise.control_std(u), rng))
    }

    fn sample_each<'a, R: Rng + ?Sized>(
        &self,
        poses: impl Iterator<Item = &'a mut Pose>,
        u: &SteerControl,
        rng: &mut R,
    ) {
        self.noise
            .sample_each(poses, u, rng, |p, drawn| self.predict(p, drawn));
    }

    fn jacobian_pose(&self, pose: &Pose, u: &SteerControl) -> Matrix3<f64> {
        let sc = trig::sin_cos(pose.theta);
        heading_jacobian(self.heading_column(sc, self.rates(u.v, u.steer), u.dt))
    }

    fn process_noise(&self, pose: &Pose, u: &SteerControl) -> Matrix3<f64> {
        self.process_noise_with(trig::sin_cos(pose.theta), &self.rate_noise(u), u.dt)
    }

    fn propagate_each<'a>(
        &self,
        items: impl Iterator<Item = (&'a mut Pose, &'a mut Matrix3<f64>)>,
        u: &SteerControl,
    ) {
        let (rates, n) = (self.rates(u.v, u.steer), self.rate_noise(u));
        each_with_heading(items, |pose, cov, sc| {
            let f = self.heading_column(sc, rates, u.dt);
            *cov = through_heading(cov, f) + self.process_noise_with(sc, &n, u.dt);
            *pose = self.moved(pose, sc, rates, u.dt);
        });
    }
}
