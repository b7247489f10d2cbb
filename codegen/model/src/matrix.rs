//! Small dense symbolic matrices (row-major) and the few operations the geometry needs.

use nhpid_sym::{Ctx, Id};

/// A `rows × cols` matrix of expressions, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Mat {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// The entries, row-major (`rows · cols` of them).
    pub data: Vec<Id>,
}

impl Mat {
    /// A matrix from its row-major entries.
    ///
    /// # Panics
    ///
    /// When `data` does not have `rows · cols` entries.
    ///
    /// ```
    /// use nhpid_model::Mat;
    /// let mut cx = nhpid_sym::Ctx::new();
    /// let (a, b) = (cx.int(1), cx.int(2));
    /// let m = Mat::new(1, 2, vec![a, b]);
    /// assert_eq!(m.get(0, 1), b);
    /// assert_eq!(m.transpose().row(1), &[b]);
    /// ```
    pub fn new(rows: usize, cols: usize, data: Vec<Id>) -> Self {
        assert_eq!(data.len(), rows * cols, "matrix data length");
        Mat { rows, cols, data }
    }

    /// The `rows × cols` zero matrix.
    pub fn zeros(ctx: &mut Ctx, rows: usize, cols: usize) -> Self {
        let z = ctx.zero();
        Mat::new(rows, cols, vec![z; rows * cols])
    }

    /// The `n × n` identity.
    ///
    /// ```
    /// use nhpid_model::Mat;
    /// let mut cx = nhpid_sym::Ctx::new();
    /// let i = Mat::identity(&mut cx, 2);
    /// let x = cx.symbol("x", nhpid_sym::SymbolKind::Coordinate);
    /// let m = Mat::from_fn(2, 2, |r, c| if r == c { x } else { cx.zero() });
    /// assert_eq!(i.mul(&mut cx, &m), m);
    /// ```
    pub fn identity(ctx: &mut Ctx, n: usize) -> Self {
        let z = ctx.zero();
        let o = ctx.one();
        Mat::new(
            n,
            n,
            (0..n * n)
                .map(|k| if k / n == k % n { o } else { z })
                .collect(),
        )
    }

    /// The matrix whose entry `(i, j)` is `f(i, j)`.
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> Id) -> Self {
        let mut data = Vec::with_capacity(rows * cols);
        for i in 0..rows {
            for j in 0..cols {
                data.push(f(i, j));
            }
        }
        Mat::new(rows, cols, data)
    }

    /// Entry `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> Id {
        self.data[i * self.cols + j]
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[Id] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// The transpose.
    pub fn transpose(&self) -> Mat {
        Mat::from_fn(self.cols, self.rows, |i, j| self.get(j, i))
    }

    /// Each entry mapped by `f` (same shape).
    pub fn map(&self, mut f: impl FnMut(Id) -> Id) -> Mat {
        Mat::new(
            self.rows,
            self.cols,
            self.data.iter().map(|&e| f(e)).collect(),
        )
    }

    /// The product `self · o`.
    pub fn mul(&self, ctx: &mut Ctx, o: &Mat) -> Mat {
        assert_eq!(self.cols, o.rows, "matrix product shapes");
        let mut data = Vec::with_capacity(self.rows * o.cols);
        for i in 0..self.rows {
            for j in 0..o.cols {
                let terms: Vec<Id> = (0..self.cols)
                    .map(|k| ctx.mul2(self.get(i, k), o.get(k, j)))
                    .collect();
                data.push(ctx.add(&terms));
            }
        }
        Mat::new(self.rows, o.cols, data)
    }

    /// The product with a column vector, `self · v`.
    pub fn mul_vec(&self, ctx: &mut Ctx, v: &[Id]) -> Vec<Id> {
        assert_eq!(self.cols, v.len(), "matrix-vector shapes");
        (0..self.rows)
            .map(|i| {
                let terms: Vec<Id> = (0..self.cols)
                    .map(|k| ctx.mul2(self.get(i, k), v[k]))
                    .collect();
                ctx.add(&terms)
            })
            .collect()
    }

    /// `selfᵀ v`.
    pub fn tr_mul_vec(&self, ctx: &mut Ctx, v: &[Id]) -> Vec<Id> {
        assert_eq!(self.rows, v.len(), "transposed matrix-vector shapes");
        (0..self.cols)
            .map(|j| {
                let terms: Vec<Id> = (0..self.rows)
                    .map(|k| ctx.mul2(self.get(k, j), v[k]))
                    .collect();
                ctx.add(&terms)
            })
            .collect()
    }

    /// The sum `self + o` (same shape).
    pub fn add(&self, ctx: &mut Ctx, o: &Mat) -> Mat {
        Mat::from_fn(self.rows, self.cols, |i, j| {
            ctx.add2(self.get(i, j), o.get(i, j))
        })
    }

    /// The difference `self − o` (same shape).
    pub fn sub(&self, ctx: &mut Ctx, o: &Mat) -> Mat {
        Mat::from_fn(self.rows, self.cols, |i, j| {
            ctx.sub(self.get(i, j), o.get(i, j))
        })
    }

    /// Every entry times `s`.
    pub fn scale(&self, ctx: &mut Ctx, s: Id) -> Mat {
        self.map(|e| ctx.mul2(s, e))
    }

    /// Whether every off-diagonal entry is the literal zero.
    pub fn is_diagonal(&self, ctx: &Ctx) -> bool {
        (0..self.rows).all(|i| {
            (0..self.cols)
                .all(|j| i == j || ctx.as_rational(self.get(i, j)).is_some_and(|r| r.is_zero()))
        })
    }

    /// Inverse by the adjugate for `k ≤ 3` (closed forms for small systems).
    pub fn inverse_small(&self, ctx: &mut Ctx) -> Option<Mat> {
        assert_eq!(self.rows, self.cols);
        let a = |i: usize, j: usize| self.get(i, j);
        match self.rows {
            0 => Some(self.clone()),
            1 => {
                let o = ctx.one();
                Some(Mat::new(1, 1, vec![ctx.div(o, a(0, 0))]))
            }
            2 => {
                let ad = ctx.mul2(a(0, 0), a(1, 1));
                let bc = ctx.mul2(a(0, 1), a(1, 0));
                let det = ctx.sub(ad, bc);
                let inv = {
                    let o = ctx.one();
                    ctx.div(o, det)
                };
                let m01 = ctx.neg(a(0, 1));
                let m10 = ctx.neg(a(1, 0));
                let adj = [a(1, 1), m01, m10, a(0, 0)];
                Some(Mat::new(
                    2,
                    2,
                    adj.iter().map(|&e| ctx.mul2(inv, e)).collect(),
                ))
            }
            3 => {
                let mut cof = [[ctx.zero(); 3]; 3];
                // `i`, `j` are the cofactor's row and column and choose the minor's.
                #[allow(clippy::needless_range_loop)]
                for i in 0..3 {
                    for j in 0..3 {
                        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
                        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
                        let p = ctx.mul2(a(r0, c0), a(r1, c1));
                        let q = ctx.mul2(a(r0, c1), a(r1, c0));
                        cof[i][j] = ctx.sub(p, q);
                    }
                }
                let terms: Vec<Id> = (0..3).map(|j| ctx.mul2(a(0, j), cof[0][j])).collect();
                let det = ctx.add(&terms);
                let o = ctx.one();
                let inv = ctx.div(o, det);
                Some(Mat::from_fn(3, 3, |i, j| ctx.mul2(inv, cof[j][i])))
            }
            _ => None,
        }
    }
}

/// `a · b`.
pub fn dot(ctx: &mut Ctx, a: &[Id], b: &[Id]) -> Id {
    let terms: Vec<Id> = a.iter().zip(b).map(|(&x, &y)| ctx.mul2(x, y)).collect();
    ctx.add(&terms)
}

/// `a + b`, `a - b`, `s·a` on vectors.
pub fn vadd(ctx: &mut Ctx, a: &[Id], b: &[Id]) -> Vec<Id> {
    a.iter().zip(b).map(|(&x, &y)| ctx.add2(x, y)).collect()
}

pub fn vsub(ctx: &mut Ctx, a: &[Id], b: &[Id]) -> Vec<Id> {
    a.iter().zip(b).map(|(&x, &y)| ctx.sub(x, y)).collect()
}

pub fn vscale(ctx: &mut Ctx, s: Id, a: &[Id]) -> Vec<Id> {
    a.iter().map(|&x| ctx.mul2(s, x)).collect()
}

/// The constant `1/2`.
pub fn half(ctx: &mut Ctx) -> Id {
    ctx.num(nhpid_sym::Rational::new(1, 2).expect("1/2 is a valid rational"))
}
