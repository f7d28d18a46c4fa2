//! The regularised least-squares fit of the paper's equation: for each box value `a`,
//!
//! `min Σ_i w_i (a(t_i) − a_i)² + λ ∫_{t_1}^{t_N} a''(t)² dt`,
//!
//! with `t` in **seconds** (λ has units of s³: rescaling time by `s` rescales the penalty by
//! `s⁻³`, so the same λ in ms or µs only interpolates; `../shared/notes/spline.md`). The normal
//! equations `(BᵀWB + λΩ) c = BᵀWy` are banded (half-bandwidth 3), assembled in O(N) and solved
//! by a banded Cholesky factorisation, once for all four box values.

use crate::banded::SymmetricBand;
use crate::bspline::{CubicBasis, ORDER};
use crate::error::{AnnotateError, Result};
use crate::keyframes::{Keyframe, validate};
use crate::trajectory::{Extrapolation, SplineTrajectory};

/// The AE-UAV smoothing weight λ, s³ (time in seconds).
pub const DEFAULT_LAMBDA: f64 = 0.001;

/// The most knot spans [`Knots::Spacing`] may create per keyframe.
const MAX_PIECES_PER_KEYFRAME: f64 = 16.0;

/// Where the spline's breakpoints (distinct knots) go.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Knots {
    /// A breakpoint at every keyframe (N + 2 control points), as SciPy's
    /// `make_smoothing_spline`; the minimiser is then the natural smoothing spline. Needs
    /// `λ > 0` (with λ = 0 the data do not determine the two extra control points).
    #[default]
    AtKeyframes,
    /// Breakpoints at every keyframe but the second and the second-to-last (N control points,
    /// de Boor's not-a-knot end condition). With λ = 0 this is the interpolating cubic spline.
    NotAKnot,
    /// Evenly spaced breakpoints from the first to the last keyframe, at most this far apart, s.
    Spacing {
        /// The largest breakpoint spacing, seconds.
        seconds: f64,
    },
}

/// How to fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Curvature penalty λ, s³ (time in seconds). Default [`DEFAULT_LAMBDA`].
    pub lambda: f64,
    /// Breakpoint placement. Default [`Knots::AtKeyframes`].
    pub knots: Knots,
    /// Policy for times outside the keyframe span. Default [`Extrapolation::Refuse`].
    pub extrapolation: Extrapolation,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            lambda: DEFAULT_LAMBDA,
            knots: Knots::AtKeyframes,
            extrapolation: Extrapolation::Refuse,
        }
    }
}

/// Fits the four box values of `keyframes` (at least 4, strictly increasing times, finite,
/// positive sizes and weights).
pub fn fit(keyframes: &[Keyframe], options: &FitOptions) -> Result<SplineTrajectory> {
    validate(keyframes, ORDER)?;
    if !(options.lambda.is_finite() && options.lambda >= 0.0) {
        return Err(AnnotateError::BadOption {
            name: "lambda",
            value: options.lambda,
            reason: "the curvature penalty must be finite and non-negative",
        });
    }
    let origin = keyframes[0].timestamp_micros;
    let seconds: Vec<f64> = keyframes
        .iter()
        .map(|k| (k.timestamp_micros - origin) as f64 * 1e-6)
        .collect();
    let breakpoints = breakpoints(&seconds, options)?;
    let basis = CubicBasis::new(breakpoints);
    let n = basis.len();
    let mut normal = SymmetricBand::zeros(n);
    let mut rhs = vec![[0.0f64; 4]; n];
    for (k, &t) in keyframes.iter().zip(&seconds) {
        let local = basis.at(t);
        let values = local.values[0];
        for a in 0..ORDER {
            let wa = k.weight * values[a];
            for (b, vb) in values.iter().enumerate().skip(a) {
                normal.add(local.first + a, local.first + b, wa * vb);
            }
            for (r, y) in rhs[local.first + a].iter_mut().zip(k.values()) {
                *r += wa * y;
            }
        }
    }
    if options.lambda > 0.0 {
        normal.add_scaled(&basis.curvature_gram(), options.lambda);
    }
    let factor = normal.cholesky().map_err(|row| AnnotateError::Underdetermined {
        row,
        size: n,
        hint: match options.knots {
            Knots::AtKeyframes => "a breakpoint at every keyframe needs lambda > 0; use not-a-knot for lambda = 0",
            Knots::NotAKnot => "keyframes too close together for double precision",
            Knots::Spacing { .. } => "with lambda = 0 every knot span needs enough keyframes; raise lambda or the spacing",
        },
    })?;
    factor.solve_in_place(&mut rhs);
    Ok(SplineTrajectory {
        origin_micros: origin,
        end_micros: keyframes[keyframes.len() - 1].timestamp_micros,
        basis,
        coefficients: rhs,
        extrapolation: options.extrapolation,
    })
}

fn breakpoints(seconds: &[f64], options: &FitOptions) -> Result<Vec<f64>> {
    let n = seconds.len();
    Ok(match options.knots {
        Knots::AtKeyframes => seconds.to_vec(),
        Knots::NotAKnot => seconds
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != 1 && i != n - 2)
            .map(|(_, &t)| t)
            .collect(),
        Knots::Spacing { seconds: spacing } => {
            if !(spacing.is_finite() && spacing > 0.0) {
                return Err(AnnotateError::BadOption {
                    name: "knot spacing",
                    value: spacing,
                    reason: "the knot spacing must be a positive number of seconds",
                });
            }
            let span = seconds[n - 1];
            let pieces = (span / spacing).ceil().max(1.0);
            if pieces > MAX_PIECES_PER_KEYFRAME * n as f64 {
                return Err(AnnotateError::BadOption {
                    name: "knot spacing",
                    value: spacing,
                    reason: "more than 16 knot spans per keyframe: the data cannot determine them",
                });
            }
            let pieces = pieces as usize;
            (0..=pieces)
                .map(|k| span * k as f64 / pieces as f64)
                .collect()
        }
    })
}

#[cfg(test)]
#[allow(clippy::needless_range_loop, clippy::float_cmp)] // matrix oracles index; exact values are the point
mod tests {
    use super::*;
    use crate::trajectory::Trajectory;

    fn noisy(n: usize, seed: u64) -> Vec<Keyframe> {
        let mut state = seed;
        let mut noise = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        (0..n)
            .map(|i| {
                // 15 fps with jitter, a turning target.
                let t = (i as f64 * 66_667.0 + 5_000.0 * noise()).round() as i64 + 1_000_000;
                let s = t as f64 * 1e-6;
                let mut k = Keyframe::new(
                    t,
                    [
                        300.0 + 80.0 * (1.3 * s).sin() + noise(),
                        200.0 + 40.0 * (0.7 * s).cos() + noise(),
                        30.0 + 5.0 * s + noise(),
                        20.0 + noise(),
                    ],
                );
                k.weight = 1.0 + 0.5 * (noise() + 0.5);
                k
            })
            .collect()
    }

    #[test]
    fn lambda_zero_not_a_knot_reproduces_a_cubic_exactly() {
        let cubic = |s: f64| 3.0 - 2.0 * s + 5.0 * s * s - 1.5 * s * s * s;
        let times = [
            0i64, 50_000, 130_000, 200_000, 260_000, 400_000, 410_000, 600_000,
        ];
        let keyframes: Vec<Keyframe> = times
            .iter()
            .map(|&t| {
                let s = t as f64 * 1e-6;
                Keyframe::new(t, [cubic(s), 2.0 * cubic(s), 10.0 + cubic(s), 7.0])
            })
            .collect();
        let options = FitOptions {
            lambda: 0.0,
            knots: Knots::NotAKnot,
            ..FitOptions::default()
        };
        let trajectory = fit(&keyframes, &options).expect("square interpolation problem");
        for t in (0..=600_000).step_by(7_919) {
            let s = t as f64 * 1e-6;
            let d = trajectory.derivatives_at(t).expect("inside");
            assert!((d.value[0] - cubic(s)).abs() < 1e-9, "value at {t}");
            let slope = -2.0 + 10.0 * s - 4.5 * s * s;
            assert!((d.velocity[0] - slope).abs() < 1e-7, "slope at {t}");
            assert!(
                (d.acceleration[0] - (10.0 - 9.0 * s)).abs() < 1e-6,
                "curvature at {t}"
            );
            assert!((d.value[3] - 7.0).abs() < 1e-9);
        }
    }

    #[test]
    fn equals_a_dense_normal_equations_solve() {
        for (n, knots, lambda) in [
            (9, Knots::AtKeyframes, 1e-3),
            (12, Knots::AtKeyframes, 0.3),
            (10, Knots::NotAKnot, 1e-3),
            (14, Knots::Spacing { seconds: 0.2 }, 1e-2),
        ] {
            let keyframes = noisy(n, n as u64);
            let options = FitOptions {
                lambda,
                knots,
                ..FitOptions::default()
            };
            let trajectory = fit(&keyframes, &options).expect("well posed");
            let basis = trajectory.basis();
            let m = basis.len();
            let omega = basis.curvature_gram();
            let mut a = nalgebra::DMatrix::<f64>::zeros(m, m);
            let mut b = nalgebra::DMatrix::<f64>::zeros(m, 4);
            for k in &keyframes {
                let mut row = vec![0.0; m];
                let local = basis.at(trajectory.seconds(k.timestamp_micros));
                row[local.first..local.first + ORDER].copy_from_slice(&local.values[0]);
                for i in 0..m {
                    for j in 0..m {
                        a[(i, j)] += k.weight * row[i] * row[j];
                    }
                    for (c, y) in k.values().iter().enumerate() {
                        b[(i, c)] += k.weight * row[i] * y;
                    }
                }
            }
            for i in 0..m {
                for j in 0..m {
                    a[(i, j)] += lambda * omega.get(i, j);
                }
            }
            let want = a.lu().solve(&b).expect("regular");
            for (j, point) in trajectory.control_points().iter().enumerate() {
                for c in 0..4 {
                    let w = want[(j, c)];
                    assert!(
                        (point[c] - w).abs() < 1e-9 * (1.0 + w.abs()),
                        "{knots:?} c[{j}][{c}]: {} vs {w}",
                        point[c]
                    );
                }
            }
        }
    }

    #[test]
    fn the_fit_is_a_minimum_of_the_objective() {
        let keyframes = noisy(20, 3);
        let options = FitOptions::default();
        let trajectory = fit(&keyframes, &options).expect("well posed");
        let objective = |points: &[[f64; 4]]| {
            let mut t = trajectory.clone();
            t.coefficients = points.to_vec();
            let data: f64 = keyframes
                .iter()
                .map(|k| {
                    let v = t.values_within(k.timestamp_micros);
                    k.weight * (v[0] - k.cx).powi(2)
                })
                .sum();
            let omega = t.basis().curvature_gram();
            let c: Vec<f64> = points.iter().map(|p| p[0]).collect();
            let mut penalty = 0.0;
            for i in 0..c.len() {
                for j in 0..c.len() {
                    penalty += c[i] * omega.get(i, j) * c[j];
                }
            }
            data + options.lambda * penalty
        };
        let best = objective(trajectory.control_points());
        for j in 0..trajectory.control_points().len() {
            for delta in [-1e-3, 1e-3] {
                let mut points = trajectory.control_points().to_vec();
                points[j][0] += delta;
                assert!(
                    objective(&points) > best,
                    "moving c[{j}] by {delta} lowered the objective"
                );
            }
        }
    }

    #[test]
    fn straight_lines_pass_any_penalty_untouched() {
        let keyframes: Vec<Keyframe> = (0..8)
            .map(|i| {
                let t = i * 66_667;
                let s = t as f64 * 1e-6;
                Keyframe::new(t, [10.0 + 400.0 * s, 50.0 - 30.0 * s, 20.0, 20.0 + 3.0 * s])
            })
            .collect();
        for lambda in [1e-3, 1.0, 1e3] {
            let options = FitOptions {
                lambda,
                ..FitOptions::default()
            };
            let trajectory = fit(&keyframes, &options).expect("well posed");
            let d = trajectory.derivatives_at(200_000).expect("inside");
            // Heavier penalties condition the system worse (λ/h³ against 1): 1e-6 px at λ = 1e3.
            assert!(
                (d.value[0] - 90.0).abs() < 1e-6 && (d.velocity[0] - 400.0).abs() < 1e-4,
                "{lambda}: {d:?}"
            );
            assert!(
                d.acceleration.iter().all(|a| a.abs() < 1e-5),
                "{:?}",
                d.acceleration
            );
        }
    }

    #[test]
    fn second_derivative_is_continuous_at_every_keyframe() {
        let keyframes = noisy(15, 9);
        let trajectory = fit(&keyframes, &FitOptions::default()).expect("well posed");
        for k in &keyframes[1..keyframes.len() - 1] {
            let t = k.timestamp_micros;
            let left = trajectory
                .derivatives_at(t - 1)
                .expect("inside")
                .acceleration;
            let right = trajectory
                .derivatives_at(t + 1)
                .expect("inside")
                .acceleration;
            for c in 0..4 {
                // a''' is bounded, so 2 µs apart the curvature differs by a tiny amount only.
                assert!(
                    (left[c] - right[c]).abs() < 1e-2 * (1.0 + left[c].abs()),
                    "a'' jumps at {t}"
                );
            }
        }
    }

    #[test]
    fn refuses_ill_posed_fits_with_a_reason() {
        let keyframes = noisy(6, 1);
        let zero = FitOptions {
            lambda: 0.0,
            ..FitOptions::default()
        };
        let error = fit(&keyframes, &zero).expect_err("underdetermined");
        assert!(error.to_string().contains("not-a-knot"), "{error}");
        let nan = FitOptions {
            lambda: f64::NAN,
            ..FitOptions::default()
        };
        assert!(matches!(
            fit(&keyframes, &nan),
            Err(AnnotateError::BadOption { name: "lambda", .. })
        ));
        let spacing = FitOptions {
            knots: Knots::Spacing { seconds: 1e-6 },
            ..FitOptions::default()
        };
        assert!(fit(&keyframes, &spacing).is_err());
        assert!(matches!(
            fit(&keyframes[..3], &FitOptions::default()),
            Err(AnnotateError::TooFewKeyframes { found: 3 })
        ));
    }

    #[test]
    fn outside_the_span_is_refused_or_clamped() {
        let keyframes = noisy(8, 2);
        let (start, end) = (keyframes[0].timestamp_micros, keyframes[7].timestamp_micros);
        let trajectory = fit(&keyframes, &FitOptions::default()).expect("well posed");
        let error = trajectory.values_at(end + 1).expect_err("refused");
        assert!(
            error.to_string().contains("outside the annotated span"),
            "{error}"
        );
        let clamped = trajectory.with_extrapolation(Extrapolation::Clamp);
        assert_eq!(
            clamped.values_at(start - 10_000).ok(),
            clamped.values_at(start).ok()
        );
        let held = clamped.derivatives_at(end + 5).expect("clamped");
        assert_eq!(held.velocity, [0.0; 4]);
    }
}
