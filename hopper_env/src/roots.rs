//! Bracketing root finder shared by event location, the fixed-point baselines and the
//! oracle.

/// Result of [`illinois`]: the final bracket and the iterate with the smallest |f|.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    /// Bracket end where f > 0.
    pub a: f64,
    /// Bracket end where f <= 0 (the far side of the crossing).
    pub b: f64,
    /// Iterate (or bracket end) with the smallest |f| seen.
    pub best: f64,
    /// f at `best`.
    pub best_f: f64,
}

/// Illinois variant of regula falsi on a bracket with `fa > 0 >= fb`: superlinear and
/// never leaves the bracket (bisection where the secant point falls outside it or a
/// value is infinite). Stops when |f| <= `f_tol` at an iterate, when `b - a <= x_tol`,
/// or after `max_iter` evaluations. Errors of `f` are passed on.
pub fn illinois<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    (mut a, mut b): (f64, f64),
    (mut fa, mut fb): (f64, f64),
    x_tol: f64,
    f_tol: f64,
    max_iter: u32,
) -> Result<Root, E> {
    let (mut best, mut best_f) = if fa.abs() < fb.abs() {
        (a, fa)
    } else {
        (b, fb)
    };
    let mut side = 0i8;
    for _ in 0..max_iter {
        if b - a <= x_tol {
            break;
        }
        let c = (fa * b - fb * a) / (fa - fb);
        let c = if c > a && c < b { c } else { 0.5 * (a + b) };
        let fc = f(c)?;
        if fc.abs() < best_f.abs() {
            best = c;
            best_f = fc;
        }
        if fc > 0.0 {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        } else {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        }
        if fc.abs() <= f_tol {
            break;
        }
    }
    Ok(Root { a, b, best, best_f })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    #[test]
    fn finds_a_cubic_root_to_the_tolerance_and_keeps_the_bracket() {
        let f = |x: f64| Ok::<f64, Infallible>(2.0 - x * x * x);
        let r = illinois(f, (0.0, 3.0), (2.0, -25.0), 1e-14, 0.0, 200).unwrap();
        let root = 2f64.cbrt();
        // Either the bracket closed, or an iterate hit f = 0 exactly.
        assert!(r.a <= root && root <= r.b, "{r:?}");
        assert!(r.b - r.a <= 1e-14 || r.best_f == 0.0, "{r:?}");
        assert!((r.best - root).abs() < 1e-14);
    }

    #[test]
    fn stops_on_the_residual_and_passes_errors_on() {
        let mut calls = 0;
        let r = illinois(
            |x: f64| {
                calls += 1;
                Ok::<f64, Infallible>(1.0 - x)
            },
            (0.0, 4.0),
            (1.0, -3.0),
            0.0,
            1e-12,
            100,
        )
        .unwrap();
        assert!((r.best - 1.0).abs() < 1e-12 && calls < 5);
        let e = illinois(|_| Err("bad"), (0.0, 1.0), (1.0, -1.0), 0.0, 0.0, 10);
        assert_eq!(e, Err("bad"));
    }
}
