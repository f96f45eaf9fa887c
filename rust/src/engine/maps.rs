//! Analytic turbomachinery maps scaled to the design point: TASOPT speed
//! lines and efficiency for the fan and HPC, TASOPT turbine efficiency, the
//! Stodola ellipse of turbine flow capacity (choked = fixed capacity).
//!
//! Compressor coordinates are ratios to design: N = Nc/Nc_D, m = Wc/Wc_D,
//! p = (PR − 1)/(PR_D − 1). The speed line p = N^(ab) + 2Nk ln(1 − (m − N^b)/k)
//! is inverted here for m(p, N), so p can be the Newton unknown and m stays
//! left of the choke asymptote N^b + k for every p.
//!
//! β lines: β = (m − N^b)/k, the flow right of the spine in units of k, cuts
//! every speed line once (β → 1 is choke). Along a speed line the slope is
//! dp/dm = −2N/(1 − β): steep near choke, flattening towards surge. The
//! surge line is one β line of the map (β_s < 0), the line where the speed
//! line has flattened to a fraction 1/(1 − β_s) of its slope on the spine.

use super::params::{CompressorShape, TurbineShape};

/// One compressor operating point read from the map.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompressorPoint {
    /// Pressure ratio.
    pub pr: f64,
    /// Corrected flow, ratio to design.
    pub m: f64,
    /// Polytropic efficiency.
    pub eff: f64,
    /// Surge margin, % (SAE form at constant corrected speed).
    pub surge_margin: f64,
    /// The spine at the point's speed in map coordinates, N^b and N^(ab),
    /// as the speed line was read (from one logarithm).
    pub spine_m: f64,
    pub spine_p: f64,
}

/// A compressor map scaled to its design PR and efficiency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompressorMap {
    pub shape: CompressorShape,
    pub pr_design: f64,
    pub eff_design: f64,
    /// Unscaled efficiency factor at the design point, so eff = eff_design there.
    eff_norm: f64,
    /// Map coordinates of the design point on the N = 1 line: the design sits
    /// a fraction `design_beta` of k right of the spine (0 = on the spine).
    p_map_design: f64,
    m_map_design: f64,
    /// The surge line is the β line β = surge_beta (m_s = N^b + β_s k),
    /// the one through the design speed line's point of the shape's design
    /// surge margin.
    surge_beta: f64,
    /// ln(1 − β_s), for [`CompressorMap::clear_of_surge`].
    ln_surge_gap: f64,
}

impl CompressorMap {
    pub fn new(shape: CompressorShape, pr_design: f64, eff_design: f64) -> Self {
        let mut map = CompressorMap {
            shape,
            pr_design,
            eff_design,
            eff_norm: 1.0,
            p_map_design: 1.0 + 2.0 * shape.k * (1.0 - shape.design_beta).ln(),
            m_map_design: 1.0 + shape.design_beta * shape.k,
            surge_beta: -1.0,
            ln_surge_gap: 2f64.ln(),
        };
        map.eff_norm = map.eff_factor(map.p_map_design, map.m_map_design);
        map.surge_beta = map.beta_for_design_margin();
        map.ln_surge_gap = (1.0 - map.surge_beta).ln();
        map
    }

    /// The surge β line giving the design surge margin, by bisection (the
    /// margin grows monotonically as the line moves left, to lower β).
    fn beta_for_design_margin(&self) -> f64 {
        let target = self.shape.design_surge_margin;
        let margin = |beta: f64| {
            let probe = CompressorMap {
                surge_beta: beta,
                ..*self
            };
            probe.surge_margin(self.pr_design, self.m_map_design, 1.0)
        };
        // Between the design β line and far left (β = −200: the speed line
        // there is 200 times flatter than at choke).
        let (mut lo, mut hi) = (-200.0, self.shape.design_beta);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            // NaN: the line reached zero flow, where the margin is unbounded.
            if margin(mid).is_nan() || margin(mid) > target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The surge β line (map coordinates, fraction of k from the spine).
    pub fn surge_beta(&self) -> f64 {
        self.surge_beta
    }

    /// Flow on the speed line N at normalised pressure rise p.
    #[inline]
    pub fn flow(&self, p: f64, n: f64) -> f64 {
        self.flow_and_spine(p, n).0
    }

    /// The flow, and the spine (N^b, N^(ab)) it is read from.
    #[inline]
    fn flow_and_spine(&self, p: f64, n: f64) -> (f64, f64, f64) {
        let s = &self.shape;
        // N^b and N^(ab) from one logarithm.
        let ln_n = n.ln();
        let spine_m = (s.b * ln_n).exp();
        let spine_p = (s.a * s.b * ln_n).exp();
        let m = spine_m + s.k * (1.0 - ((p - spine_p) / (2.0 * n * s.k)).exp());
        (m, spine_m, spine_p)
    }

    /// TASOPT efficiency shape (unscaled): 1 − C|p/m^(a+da−1) − m|^c − D|m/m_o − 1|^d.
    #[inline]
    fn eff_factor(&self, p: f64, m: f64) -> f64 {
        let s = &self.shape;
        let ridge = (p / m.powf(s.a + s.da - 1.0) - m).abs();
        let peak = (m / s.m_o - 1.0).abs();
        1.0 - s.cc * power(ridge, s.c) - s.dd * power(peak, s.d)
    }

    /// Reads the map at normalised pressure rise p and corrected speed n
    /// (both ratios to design; the map's own coordinates are rescaled). The
    /// surge margin is left at 0: it is not needed inside Newton, see
    /// [`CompressorMap::surge_margin_at`].
    pub fn point(&self, p: f64, n: f64) -> CompressorPoint {
        let p_map = p * self.p_map_design;
        let (m_map, spine_m, spine_p) = self.flow_and_spine(p_map, n);
        let pr = 1.0 + p * (self.pr_design - 1.0);
        let eff = self.eff_design * self.eff_factor(p_map, m_map) / self.eff_norm;
        CompressorPoint {
            pr,
            m: m_map / self.m_map_design,
            eff,
            surge_margin: 0.0,
            spine_m,
            spine_p,
        }
    }

    /// Normalised pressure rise of the spine (m = N^b) at corrected speed n:
    /// a start that is always inside the map.
    pub fn spine_pressure_rise(&self, n: f64) -> f64 {
        let s = &self.shape;
        n.powf(s.a * s.b) / self.p_map_design
    }

    /// Surge margin (%) of a point read at corrected speed n.
    pub fn surge_margin_at(&self, pt: &CompressorPoint, n: f64) -> f64 {
        self.surge_margin(pt.pr, pt.m * self.m_map_design, n)
    }

    /// Whether the surge margin of `pt`, read at corrected speed n, is
    /// certainly non-negative: true only where `surge_margin_at(pt, n)` is
    /// ≥ 0 (so not NaN). It uses the spine the point was read on instead of
    /// the margin's own powers of N, which agree with them to ~1e-12
    /// relative, and says true only where that puts the margin clearly
    /// (1e-3 %) above 0 without cancellation in m_s; false leaves the
    /// answer to the margin itself. The dynamics check surge this way at
    /// every solve and compute the margin only for the monitored outputs.
    pub fn clear_of_surge(&self, pt: &CompressorPoint, n: f64) -> bool {
        let s = &self.shape;
        // With β_s ≤ 0 the surge pressure rise adds positive terms.
        if self.surge_beta > 0.0 {
            return false;
        }
        let m_surge = pt.spine_m + self.surge_beta * s.k;
        let p_surge = pt.spine_p + 2.0 * n * s.k * self.ln_surge_gap;
        let pr_surge = 1.0 + p_surge / self.p_map_design * (self.pr_design - 1.0);
        let m = pt.m * self.m_map_design;
        let margin = (pr_surge / pt.pr * m / m_surge - 1.0) * 100.0;
        m_surge > 1e-3 * pt.spine_m && margin > 1e-3
    }

    /// Surge margin (%) = (PR_s/PR · m/m_s − 1)·100 at constant speed, with
    /// the surge line on the β line β_s: m_s = N^b + β_s k,
    /// p_s = N^(ab) + 2Nk ln(1 − β_s) (map coordinates). Where that line
    /// reaches zero flow (a speed far below idle) the margin is NaN.
    fn surge_margin(&self, pr: f64, m: f64, n: f64) -> f64 {
        let s = &self.shape;
        let spine_m = n.powf(s.b);
        let m_surge = spine_m + self.surge_beta * s.k;
        if m_surge <= 0.0 {
            return f64::NAN;
        }
        let p_surge = spine_m.powf(s.a) + 2.0 * n * s.k * (1.0 - self.surge_beta).ln();
        let pr_surge = 1.0 + p_surge / self.p_map_design * (self.pr_design - 1.0);
        (pr_surge / pr * m / m_surge - 1.0) * 100.0
    }
}

/// x^e for x ≥ 0, by repeated multiplication when e is a small integer
/// (TASOPT's exponents are), which is several times cheaper than powf.
#[inline]
fn power(x: f64, e: f64) -> f64 {
    // `e as u32` truncates, so this is e == trunc(e) without a libm call.
    if (0.0..=8.0).contains(&e) && (e as u32) as f64 == e {
        powi_by_squaring(x, e as u32)
    } else {
        x.powf(e)
    }
}

/// x^n by binary powering in the order of the runtime's `powi`
/// (`__powidf2`: y = x if n is odd, then x ← x², y ← y·x for each further
/// set bit), so the same bits as `x.powi(n)`, inline instead of a call.
#[inline]
fn powi_by_squaring(mut x: f64, mut n: u32) -> f64 {
    let mut y = if n % 2 == 1 { x } else { 1.0 };
    n >>= 1;
    while n > 0 {
        x *= x;
        if n % 2 == 1 {
            y *= x;
        }
        n >>= 1;
    }
    y
}

/// Turbine polytropic efficiency with TASOPT fall-off, at pressure ratio
/// ratio `pr_ratio` = π/π_D and speed-flow ratio `nm_ratio` = N m/(N m)_D.
#[inline]
pub fn turbine_efficiency(
    shape: &TurbineShape,
    eff_design: f64,
    pr_ratio: f64,
    nm_ratio: f64,
) -> f64 {
    let dp = 1.0 - pr_ratio;
    let dn = 1.0 - nm_ratio;
    eff_design * (1.0 - shape.pcon * dp * dp - shape.ncon * dn * dn)
}

/// Stodola ellipse flow capacity, ratio to design, at turbine pressure
/// ratio `pr`: √(1 − 1/π²)/√(1 − 1/π_D²).
#[inline]
pub fn stodola_capacity(pr: f64, pr_design: f64) -> f64 {
    let ellipse = |x: f64| (1.0 - 1.0 / (x * x)).max(0.0).sqrt();
    ellipse(pr) / ellipse(pr_design)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::params::{FAN_TASOPT, HPC_TASOPT};

    #[test]
    fn design_point_reads_back_design_values() {
        for shape in [FAN_TASOPT, HPC_TASOPT] {
            let map = CompressorMap::new(shape, 4.0, 0.89);
            let pt = map.point(1.0, 1.0);
            assert!((pt.m - 1.0).abs() < 1e-14 && (pt.pr - 4.0).abs() < 1e-14);
            assert!((pt.eff - 0.89).abs() < 1e-14);
            let sm = map.surge_margin_at(&pt, 1.0);
            assert!((sm - shape.design_surge_margin).abs() < 1e-9, "{sm}");
        }
    }

    #[test]
    fn speed_line_inverts_the_tasopt_form() {
        let map = CompressorMap::new(FAN_TASOPT, 4.0, 0.89);
        // `flow` reads raw map coordinates: the design β does not enter.
        let (n, m): (f64, f64) = (0.8, 0.78);
        let s = FAN_TASOPT;
        let p = n.powf(s.a * s.b) + 2.0 * n * s.k * (1.0 - (m - n.powf(s.b)) / s.k).ln();
        assert!((map.flow(p, n) - m).abs() < 1e-12);
    }

    #[test]
    fn clear_of_surge_only_where_the_margin_is_not_negative() {
        // Across each map, and finely about its surge line: never clear at
        // a negative or NaN margin, always clear where the margin is plain.
        for shape in [FAN_TASOPT, HPC_TASOPT] {
            let map = CompressorMap::new(shape, 4.0, 0.89);
            let mut near = 0;
            for i in 0..=120 {
                let n = 0.3 + 0.9 * i as f64 / 120.0;
                for j in 0..=400 {
                    let p = 0.05 + 2.5 * j as f64 / 400.0;
                    let pt = map.point(p, n);
                    let margin = map.surge_margin_at(&pt, n);
                    let clear = map.clear_of_surge(&pt, n);
                    assert!(!clear || margin >= 0.0, "n {n} p {p}: {margin}");
                    // NaN counts as "not clear" too: only a margin known > 1e-2 must be clear.
                    assert!(
                        clear || margin <= 1e-2 || margin.is_nan(),
                        "n {n} p {p}: {margin}"
                    );
                    near += usize::from(margin.abs() < 1.0);
                }
            }
            assert!(near > 10, "the grid crosses the surge line ({near})");
        }
    }

    #[test]
    fn inline_powers_are_powi_bit_for_bit() {
        for n in 0..=8 {
            for k in 0..200 {
                let x = 1e-3 + 0.0173 * k as f64;
                let (ours, runtime) = (power(x, n as f64), x.powi(n));
                assert_eq!(ours.to_bits(), runtime.to_bits(), "{x}^{n}");
            }
        }
        assert_eq!(power(0.7, 2.5).to_bits(), 0.7f64.powf(2.5).to_bits());
    }

    #[test]
    fn stodola_is_one_at_design_and_rises_with_pressure_ratio() {
        assert!((stodola_capacity(2.5, 2.5) - 1.0).abs() < 1e-15);
        assert!(stodola_capacity(3.0, 2.5) > 1.0 && stodola_capacity(1.5, 2.5) < 1.0);
    }
}
