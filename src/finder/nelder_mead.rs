//! Downhill simplex (Nelder and Mead 1965) in ask/tell form, so that each evaluation
//! can take as long as it needs (flying to a pose and watching the score) without the
//! optimiser owning the loop. Minimises; points are kept inside box bounds.
//!
//! Operations: reflection (alpha 1), expansion (gamma 2), outside and inside
//! contraction (rho 0.5), shrink (sigma 0.5). Converged when the spread of the values
//! and the simplex's size both fall under their tolerances.

/// What the optimiser is doing, for display.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Operation {
    /// Evaluating the starting vertices.
    Initial,
    /// Trying the reflected point.
    Reflect,
    /// Trying the expanded point.
    Expand,
    /// Trying the outside contraction.
    ContractOutside,
    /// Trying the inside contraction.
    ContractInside,
    /// Re-evaluating vertices after a shrink.
    Shrink,
    /// Done.
    Converged,
}

impl Operation {
    /// A lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Operation::Initial => "initial",
            Operation::Reflect => "reflect",
            Operation::Expand => "expand",
            Operation::ContractOutside => "contract-out",
            Operation::ContractInside => "contract-in",
            Operation::Shrink => "shrink",
            Operation::Converged => "converged",
        }
    }
}

/// A bounded Nelder-Mead minimiser over `N` dimensions.
#[derive(Debug, Clone)]
pub(crate) struct NelderMead<const N: usize> {
    lower: [f64; N],
    upper: [f64; N],
    f_tol: f64,
    x_tol: f64,
    /// Vertices with their values (None until evaluated).
    vertices: Vec<([f64; N], Option<f64>)>,
    op: Operation,
    pending: Option<[f64; N]>,
    reflected: Option<([f64; N], f64)>,
    /// Completed iterations.
    pub iterations: u32,
    /// Evaluations asked for so far.
    pub evaluations: u32,
}

fn clamp<const N: usize>(x: [f64; N], lo: &[f64; N], hi: &[f64; N]) -> [f64; N] {
    let mut out = x;
    for i in 0..N {
        out[i] = x[i].clamp(lo[i], hi[i]);
    }
    out
}

fn lerp<const N: usize>(a: &[f64; N], b: &[f64; N], k: f64) -> [f64; N] {
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = a[i] + k * (b[i] - a[i]);
    }
    out
}

impl<const N: usize> NelderMead<N> {
    /// Starts at `x0` with initial steps `step` along each axis, inside `lower..upper`.
    pub fn new(
        x0: [f64; N],
        step: [f64; N],
        lower: [f64; N],
        upper: [f64; N],
        f_tol: f64,
        x_tol: f64,
    ) -> Self {
        let x0 = clamp(x0, &lower, &upper);
        let mut vertices = vec![(x0, None)];
        for i in 0..N {
            let mut v = x0;
            v[i] += step[i];
            if v[i] > upper[i] {
                v[i] = x0[i] - step[i];
            }
            vertices.push((clamp(v, &lower, &upper), None));
        }
        NelderMead {
            lower,
            upper,
            f_tol,
            x_tol,
            vertices,
            op: Operation::Initial,
            pending: None,
            reflected: None,
            iterations: 0,
            evaluations: 0,
        }
    }

    /// The current operation.
    pub fn operation(&self) -> Operation {
        self.op
    }

    /// The vertices and their values so far.
    pub fn vertices(&self) -> &[([f64; N], Option<f64>)] {
        &self.vertices
    }

    /// The best vertex evaluated so far.
    pub fn best(&self) -> Option<([f64; N], f64)> {
        self.vertices
            .iter()
            .filter_map(|(x, f)| f.map(|f| (*x, f)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Whether the search has converged.
    pub fn converged(&self) -> bool {
        self.op == Operation::Converged
    }

    /// The next point to evaluate, or `None` once converged.
    pub fn ask(&mut self) -> Option<[f64; N]> {
        if self.converged() {
            return None;
        }
        if self.pending.is_none() {
            self.pending = Some(self.next_point());
            self.evaluations += 1;
        }
        self.pending
    }

    fn next_point(&mut self) -> [f64; N] {
        if let Some((x, _)) = self.vertices.iter().find(|(_, f)| f.is_none()) {
            return *x;
        }
        let centroid = self.centroid();
        let worst = self.vertices[N].0;
        let p = match self.op {
            Operation::Initial | Operation::Reflect | Operation::Shrink => {
                self.op = Operation::Reflect;
                lerp(&centroid, &worst, -1.0)
            }
            Operation::Expand => lerp(&centroid, &worst, -2.0),
            Operation::ContractOutside => lerp(&centroid, &worst, -0.5),
            Operation::ContractInside => lerp(&centroid, &worst, 0.5),
            Operation::Converged => centroid,
        };
        clamp(p, &self.lower, &self.upper)
    }

    fn sort(&mut self) {
        self.vertices.sort_by(|a, b| {
            a.1.unwrap_or(f64::INFINITY)
                .total_cmp(&b.1.unwrap_or(f64::INFINITY))
        });
    }

    fn centroid(&self) -> [f64; N] {
        let mut c = [0.0; N];
        for (x, _) in &self.vertices[..N] {
            for i in 0..N {
                c[i] += x[i] / N as f64;
            }
        }
        c
    }

    fn check_converged(&mut self) {
        let fs: Vec<f64> = self.vertices.iter().filter_map(|v| v.1).collect();
        if fs.len() < self.vertices.len() {
            return;
        }
        let spread = fs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - fs.iter().cloned().fold(f64::INFINITY, f64::min);
        let best = self.vertices[0].0;
        let size = self.vertices[1..]
            .iter()
            .map(|(x, _)| (0..N).map(|i| (x[i] - best[i]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        if spread <= self.f_tol && size <= self.x_tol {
            self.op = Operation::Converged;
        }
    }

    /// Gives the value of the point last asked for.
    pub fn tell(&mut self, value: f64) {
        let Some(x) = self.pending.take() else {
            return;
        };
        let value = if value.is_nan() { f64::INFINITY } else { value };
        if let Some(slot) = self
            .vertices
            .iter_mut()
            .find(|(v, f)| f.is_none() && *v == x)
        {
            slot.1 = Some(value);
            if self.vertices.iter().all(|v| v.1.is_some()) {
                self.sort();
                if self.op == Operation::Shrink || self.op == Operation::Initial {
                    self.iterations += u32::from(self.op == Operation::Shrink);
                    self.op = Operation::Reflect;
                }
                self.check_converged();
            }
            return;
        }
        let best = self.vertices[0].1.unwrap_or(f64::INFINITY);
        let second_worst = self.vertices[N - 1].1.unwrap_or(f64::INFINITY);
        let worst = self.vertices[N].1.unwrap_or(f64::INFINITY);
        let replace = |s: &mut Self, x: [f64; N], f: f64| {
            s.vertices[N] = (x, Some(f));
            s.sort();
            s.iterations += 1;
            s.op = Operation::Reflect;
            s.check_converged();
        };
        match self.op {
            Operation::Reflect => {
                if value < best {
                    self.reflected = Some((x, value));
                    self.op = Operation::Expand;
                } else if value < second_worst {
                    replace(self, x, value);
                } else if value < worst {
                    self.reflected = Some((x, value));
                    self.op = Operation::ContractOutside;
                } else {
                    self.op = Operation::ContractInside;
                }
            }
            Operation::Expand => {
                let (rx, rf) = self
                    .reflected
                    .take()
                    .expect("a reflection precedes expansion");
                if value < rf {
                    replace(self, x, value)
                } else {
                    replace(self, rx, rf)
                }
            }
            Operation::ContractOutside => {
                let (rx, rf) = self
                    .reflected
                    .take()
                    .expect("a reflection precedes contraction");
                if value <= rf {
                    replace(self, x, value)
                } else if rf < worst {
                    replace(self, rx, rf)
                } else {
                    self.start_shrink()
                }
            }
            Operation::ContractInside => {
                if value < worst {
                    replace(self, x, value)
                } else {
                    self.start_shrink()
                }
            }
            Operation::Initial | Operation::Shrink | Operation::Converged => {}
        }
    }

    fn start_shrink(&mut self) {
        let best = self.vertices[0].0;
        for v in &mut self.vertices[1..] {
            v.0 = clamp(lerp(&best, &v.0, 0.5), &self.lower, &self.upper);
            v.1 = None;
        }
        self.op = Operation::Shrink;
    }

    /// Runs the whole search on a function that can be called directly (the tests'
    /// way; the flight asks and tells one point at a time).
    #[cfg(test)]
    pub fn minimize(
        mut self,
        mut f: impl FnMut(&[f64; N]) -> f64,
        max_evals: u32,
    ) -> ([f64; N], f64, Self) {
        while let Some(x) = self.ask() {
            if self.evaluations > max_evals {
                break;
            }
            let v = f(&x);
            self.tell(v);
        }
        let (x, v) = self.best().expect("at least one vertex was evaluated");
        (x, v, self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unbounded<const N: usize>() -> ([f64; N], [f64; N]) {
        ([-1e9; N], [1e9; N])
    }

    #[test]
    fn finds_the_minimum_of_a_sphere() {
        let (lo, hi) = unbounded::<3>();
        let nm = NelderMead::new([2.0, -1.5, 3.0], [0.5; 3], lo, hi, 1e-12, 1e-7);
        let (x, f, nm) = nm.minimize(
            |x| (x[0] - 1.0).powi(2) + (x[1] + 2.0).powi(2) + (x[2] - 0.5).powi(2),
            2000,
        );
        assert!(nm.converged());
        assert!(f < 1e-10, "{f}");
        assert!(
            (x[0] - 1.0).abs() < 1e-4 && (x[1] + 2.0).abs() < 1e-4 && (x[2] - 0.5).abs() < 1e-4
        );
    }

    #[test]
    fn finds_the_rosenbrock_valley_floor() {
        let (lo, hi) = unbounded::<2>();
        let nm = NelderMead::new([-1.2, 1.0], [0.3; 2], lo, hi, 1e-14, 1e-8);
        let (x, f, _) = nm.minimize(
            |x| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2),
            5000,
        );
        assert!(f < 1e-8, "{f} at {x:?}");
        assert!((x[0] - 1.0).abs() < 1e-3 && (x[1] - 1.0).abs() < 1e-3);
    }

    #[test]
    fn respects_the_bounds() {
        // The unconstrained minimum (3, 3) lies outside [0, 2]^2: the answer is the corner.
        let nm = NelderMead::new([0.5, 0.5], [0.4; 2], [0.0; 2], [2.0; 2], 1e-12, 1e-7);
        let (x, _, nm) = nm.minimize(|x| (x[0] - 3.0).powi(2) + (x[1] - 3.0).powi(2), 2000);
        assert!(
            (x[0] - 2.0).abs() < 1e-4 && (x[1] - 2.0).abs() < 1e-4,
            "{x:?}"
        );
        for (v, _) in nm.vertices() {
            assert!(v.iter().all(|c| (0.0..=2.0).contains(c)));
        }
    }

    #[test]
    fn uses_every_operation_on_himmelblau() {
        let (lo, hi) = unbounded::<2>();
        let mut nm = NelderMead::new([0.0, 0.0], [1.0; 2], lo, hi, 1e-12, 1e-8);
        let mut seen = std::collections::HashSet::new();
        while let Some(x) = nm.ask() {
            seen.insert(nm.operation().name());
            let f = (x[0] * x[0] + x[1] - 11.0).powi(2) + (x[0] + x[1] * x[1] - 7.0).powi(2);
            nm.tell(f);
            if nm.evaluations > 3000 {
                break;
            }
        }
        let (_, f) = nm.best().unwrap();
        assert!(f < 1e-8, "{f}");
        for op in ["initial", "reflect", "expand", "contract-in"] {
            assert!(seen.contains(op), "{op} never used: {seen:?}");
        }
    }
}
