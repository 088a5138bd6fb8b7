//! Bracketing root finders for the shaft-speed solves of [`super::shaft`]: the Illinois
//! variant of regula falsi and a geometric-mean bisection. Each takes a sign change
//! `f(lo) > 0 >= f(hi)` and returns a point of it to 1e-13 relative.
//!
//! Owns nothing but the two functions. May use: nothing else in the crate (only `f64`).

/// The Illinois variant of regula falsi (Dowell & Jarratt 1971) for a sign change of `f`,
/// with `lo < hi`, `f(lo) > 0` and `f(hi) <= 0`: superlinear (order ~1.44), so the shaft
/// update of every step takes a handful of torque evaluations instead of bisection's ~45.
/// Falls back to the midpoint whenever the secant leaves the bracket; stops when the
/// bracket is 1e-13 relative or after 200 iterations.
pub(super) fn illinois(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let mut flo = f(lo);
    let mut fhi = f(hi);
    if !(flo > 0.0) {
        return lo;
    }
    if !(fhi < 0.0) {
        return hi;
    }
    let mut side = 0i8;
    for _ in 0..200 {
        if hi - lo <= 1e-13 * hi.abs() {
            break;
        }
        // Over a bracket wider than a factor 2 split geometrically, as `bisect` does (a
        // secant across decades crawls); inside it, the Illinois secant.
        let geometric = if lo > 0.0 && hi > 2.0 * lo {
            Some(lo.sqrt() * hi.sqrt())
        } else if lo <= 0.0 && hi > 4.0 {
            Some(hi.sqrt())
        } else {
            None
        };
        let mid = match geometric {
            Some(m) => {
                side = 0;
                m
            }
            None => {
                let m = (lo * fhi - hi * flo) / (fhi - flo);
                if m > lo && m < hi { m } else { 0.5 * (lo + hi) }
            }
        };
        if !(mid > lo && mid < hi) {
            break;
        }
        let fm = f(mid);
        if fm > 0.0 {
            lo = mid;
            flo = fm;
            if side == 1 {
                fhi *= 0.5;
            }
            side = 1;
        } else if fm < 0.0 {
            hi = mid;
            fhi = fm;
            if side == -1 {
                flo *= 0.5;
            }
            side = -1;
        } else {
            return mid;
        }
    }
    0.5 * (lo + hi)
}

/// Bisection for a sign change of `f`, with `0 <= lo < hi`, `f(lo) > 0` and `f(hi) <= 0`,
/// to 1e-13 relative (or until the interval cannot shrink). Over a bracket of more than a
/// factor 2 it splits at the geometric mean (from `lo = 0`: at `sqrt(hi)` while `hi > 4`),
/// so even a bracket of hundreds of decades takes ~60 halvings, not ~1000.
pub(super) fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..400 {
        if hi - lo <= 1e-13 * hi.abs() {
            break;
        }
        let mid = if lo > 0.0 && hi > 2.0 * lo {
            lo.sqrt() * hi.sqrt()
        } else if lo <= 0.0 && hi > 4.0 {
            hi.sqrt()
        } else {
            0.5 * (lo + hi)
        };
        if !(mid > lo && mid < hi) {
            break;
        }
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
