//! Gridded tables of 1 to [`MAX_DIMENSIONS`] dimensions: multilinear interpolation between
//! breakpoints, held at the end values beyond them.
//!
//! This is AIAA S-119's (DAVE-ML 2.0) `griddedTableDef` with its defaults: linear
//! interpolation in every dimension and no extrapolation (`extrapolate="neither"`: an input
//! beyond the first or last breakpoint is taken at that breakpoint). The values are listed
//! as S-119's `dataTable` lists them, row-major with the last dimension changing fastest:
//! for breakpoints `x0` (n0 points) and `x1` (n1 points), value `[i * n1 + j]` is at
//! `(x0[i], x1[j])`.
//!
//! In one dimension the lookup is the same arithmetic as the derivative form's tables
//! ([`crate::aero::Table::lookup`]): `y[i] + t (y[i+1] - y[i])` with
//! `t = (x - x[i]) / (x[i+1] - x[i])`, the end value itself beyond an end. In more, the same
//! interpolation is applied along the last dimension first, then the next, down to the
//! first. A NaN input gives NaN. No allocation.
//!
//! May use: nothing outside [`crate::expr`].

use super::ExprError;

/// Most dimensions a table may have.
pub const MAX_DIMENSIONS: usize = 4;

/// A validated gridded table.
#[derive(Clone, Debug, PartialEq)]
pub struct GriddedTable {
    breakpoints: Vec<Vec<f64>>,
    values: Vec<f64>,
    /// Distance in `values` between neighbours along each dimension.
    strides: Vec<usize>,
}

impl GriddedTable {
    /// A table from its breakpoints (one strictly increasing list of finite numbers per
    /// dimension; a single breakpoint makes the table constant along its dimension) and its
    /// values (finite, as many as the product of the breakpoint counts, last dimension
    /// fastest).
    pub fn new(breakpoints: Vec<Vec<f64>>, values: Vec<f64>) -> Result<GriddedTable, ExprError> {
        let d = breakpoints.len();
        if d == 0 || d > MAX_DIMENSIONS {
            return Err(ExprError::new(format!(
                "a table has 1 to {MAX_DIMENSIONS} dimensions, this one {d}"
            )));
        }
        for (k, bp) in breakpoints.iter().enumerate() {
            if bp.is_empty() {
                return Err(ExprError::new(format!(
                    "breakpoints of dimension {} are empty",
                    k + 1
                )));
            }
            if let Some((i, v)) = bp.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(ExprError::new(format!(
                    "breakpoint {i} of dimension {} is not a finite number ({v})",
                    k + 1
                )));
            }
            if let Some(i) = (1..bp.len()).find(|&i| bp[i] <= bp[i - 1]) {
                return Err(ExprError::new(format!(
                    "breakpoints of dimension {} must be strictly increasing: entry {i} ({}) \
                     does not exceed entry {} ({})",
                    k + 1,
                    bp[i],
                    i - 1,
                    bp[i - 1]
                )));
            }
        }
        let count: usize = breakpoints.iter().map(Vec::len).product();
        if values.len() != count {
            let shape: Vec<String> = breakpoints.iter().map(|b| b.len().to_string()).collect();
            return Err(ExprError::new(format!(
                "has {} values, but its breakpoints ({}) make {count}",
                values.len(),
                shape.join(" x ")
            )));
        }
        if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ExprError::new(format!(
                "value {i} is not a finite number ({v})"
            )));
        }
        let mut strides = vec![1; d];
        for k in (0..d - 1).rev() {
            strides[k] = strides[k + 1] * breakpoints[k + 1].len();
        }
        Ok(GriddedTable {
            breakpoints,
            values,
            strides,
        })
    }

    /// Number of dimensions (arguments).
    pub fn dimensions(&self) -> usize {
        self.breakpoints.len()
    }

    pub fn breakpoints(&self) -> &[Vec<f64>] {
        &self.breakpoints
    }

    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The interpolated value at `x` (one coordinate per dimension; extra ones are
    /// ignored, missing ones panic: the compiler checks the count). No allocation.
    pub fn lookup(&self, x: &[f64]) -> f64 {
        let d = self.breakpoints.len();
        // per dimension: the base index, the step to the upper neighbour (0 at an end:
        // the end value itself) and the fraction toward it
        let mut base = 0;
        let mut step = [0usize; MAX_DIMENSIONS];
        let mut frac = [0.0f64; MAX_DIMENSIONS];
        for k in 0..d {
            let bp = &self.breakpoints[k];
            let v = x[k];
            if v.is_nan() {
                return f64::NAN;
            }
            let n = bp.len();
            let (i, s, t) = if v <= bp[0] {
                (0, 0, 0.0)
            } else if v >= bp[n - 1] {
                (n - 1, 0, 0.0)
            } else {
                // first breakpoint strictly above v: 1 <= j <= n - 1
                let j = bp.partition_point(|&b| b <= v);
                (j - 1, 1, (v - bp[j - 1]) / (bp[j] - bp[j - 1]))
            };
            base += i * self.strides[k];
            step[k] = s * self.strides[k];
            frac[k] = t;
        }
        // the 2^d corners, corner c taking the upper neighbour along dimension k where bit
        // (d - 1 - k) of c is set (so the last dimension is the fastest bit)
        let corners = 1usize << d;
        let mut v = [0.0f64; 1 << MAX_DIMENSIONS];
        for (c, slot) in v.iter_mut().enumerate().take(corners) {
            let mut at = base;
            for (k, s) in step.iter().enumerate().take(d) {
                if c & (1 << (d - 1 - k)) != 0 {
                    at += s;
                }
            }
            *slot = self.values[at];
        }
        // reduce along the last dimension first: pairs (2i, 2i + 1) differ in it
        let mut n = corners;
        for k in (0..d).rev() {
            let t = frac[k];
            n /= 2;
            for i in 0..n {
                let (lo, hi) = (v[2 * i], v[2 * i + 1]);
                v[i] = lo + t * (hi - lo);
            }
        }
        v[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_dimension_interpolates_and_holds_the_ends() {
        let t = GriddedTable::new(vec![vec![0.0, 10.0, 20.0]], vec![1.0, 3.0, -1.0]).unwrap();
        assert_eq!(t.lookup(&[5.0]), 2.0);
        assert_eq!(t.lookup(&[12.5]), 2.0);
        assert_eq!(t.lookup(&[10.0]), 3.0);
        assert_eq!(t.lookup(&[-5.0]), 1.0);
        assert_eq!(t.lookup(&[25.0]), -1.0);
        assert_eq!(t.lookup(&[20.0]), -1.0);
        assert!(t.lookup(&[f64::NAN]).is_nan());
    }

    /// A function linear in each coordinate separately, f = 1 + 2a + 3b - c + 0.5 d + a b
    /// c d, is reproduced exactly (to rounding) by multilinear interpolation anywhere
    /// inside the grid; outside, the table holds the boundary value.
    #[test]
    fn multilinear_functions_are_reproduced_in_up_to_four_dimensions() {
        let f = |x: &[f64]| {
            let g = |i: usize| x.get(i).copied().unwrap_or(0.0);
            1.0 + 2.0 * g(0) + 3.0 * g(1) - g(2) + 0.5 * g(3) + g(0) * g(1) * g(2) * g(3)
        };
        let axes = [
            vec![-1.0, 0.5, 2.0],
            vec![0.0, 1.0],
            vec![-3.0, -1.0, 0.0, 4.0],
            vec![2.0, 5.0],
        ];
        for d in 1..=MAX_DIMENSIONS {
            let bp: Vec<Vec<f64>> = axes[..d].to_vec();
            // values at the grid points, last dimension fastest
            let count: usize = bp.iter().map(Vec::len).product();
            let mut values = Vec::with_capacity(count);
            for flat in 0..count {
                let mut rem = flat;
                let mut point = vec![0.0; d];
                for k in (0..d).rev() {
                    point[k] = bp[k][rem % bp[k].len()];
                    rem /= bp[k].len();
                }
                values.push(f(&point));
            }
            let t = GriddedTable::new(bp.clone(), values).unwrap();
            let inside = [0.3, 0.25, -2.2, 3.1];
            assert!(
                (t.lookup(&inside[..d]) - f(&inside[..d])).abs() < 1e-12,
                "d {d}"
            );
            // beyond every end: the corner of the grid
            let outside = [-9.0, 7.0, 10.0, -1.0];
            let corner = [-1.0, 1.0, 4.0, 2.0];
            assert!(
                (t.lookup(&outside[..d]) - f(&corner[..d])).abs() < 1e-12,
                "d {d}"
            );
        }
    }

    #[test]
    fn two_dimensions_against_hand_values() {
        // rows x0 = 0, 1; columns x1 = 0, 10: values 0 10 / 100 110
        let t = GriddedTable::new(
            vec![vec![0.0, 1.0], vec![0.0, 10.0]],
            vec![0.0, 10.0, 100.0, 110.0],
        )
        .unwrap();
        assert_eq!(t.lookup(&[0.5, 5.0]), 55.0);
        assert_eq!(t.lookup(&[1.0, 0.0]), 100.0);
        assert_eq!(t.lookup(&[0.0, 10.0]), 10.0);
        assert_eq!(t.lookup(&[2.0, -3.0]), 100.0);
    }

    #[test]
    fn a_single_breakpoint_is_a_constant_dimension() {
        let t = GriddedTable::new(vec![vec![5.0], vec![0.0, 1.0]], vec![2.0, 4.0]).unwrap();
        assert_eq!(t.lookup(&[-100.0, 0.5]), 3.0);
    }

    #[test]
    fn rejects_bad_tables() {
        let e = GriddedTable::new(vec![vec![0.0, 1.0]], vec![1.0]).unwrap_err();
        assert!(e.message.contains("has 1 values"), "{e:?}");
        let e = GriddedTable::new(vec![vec![0.0, 0.0]], vec![1.0, 2.0]).unwrap_err();
        assert!(e.message.contains("strictly increasing"), "{e:?}");
        let e = GriddedTable::new(vec![vec![0.0, 1.0]], vec![1.0, f64::NAN]).unwrap_err();
        assert!(e.message.contains("value 1"), "{e:?}");
        let e = GriddedTable::new(vec![vec![0.0, 1.0]; 5], vec![0.0; 32]).unwrap_err();
        assert!(e.message.contains("1 to 4"), "{e:?}");
        let e = GriddedTable::new(vec![], vec![]).unwrap_err();
        assert!(e.message.contains("this one 0"), "{e:?}");
    }
}
