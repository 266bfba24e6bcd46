//! The depth-noise model: a D435-like stereo camera.
//!
//! Stereo depth error grows with the square of the distance. Intel's depth-camera tuning
//! white paper gives the RMS error of a D400 camera as
//!
//! ```text
//! sigma_z(z) = z^2 * subpixel / (focal_px * baseline_m)
//! ```
//!
//! with the D435's 50 mm baseline, a depth focal length of 424 px (at 848 x 480: half the width
//! over tan(45 degrees), Intel's formula rounding the 87-degree field of view to 90) and a
//! subpixel RMS of 0.08 for a textured scene: 3.8 mm at 1 m, 15 mm at 2 m. The renderer draws that error independently per pixel
//! (Gaussian), rounds to the depth unit (quantisation), punches holes (a base rate everywhere
//! and a higher rate next to depth edges, where stereo matching fails), and turns some
//! pixels next to depth edges into flying pixels (depths between the near and the far side of
//! the edge), which is what a D435 shows at parcel outlines. The estimator uses the same
//! `sigma_z` to size its windows and to state its uncertainty.

/// Parameters of the D435-like depth-noise model. All probabilities are per pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct DepthNoise {
    /// Stereo baseline in metres (D435: 0.050).
    pub baseline_m: f64,
    /// Depth-sensor focal length in pixels (D435 at 848 x 480: 424).
    pub focal_px: f64,
    /// RMS subpixel disparity error (0.05 to 0.1 for a textured scene; 0.08 here).
    pub subpixel: f64,
    /// Probability that a pixel has no depth, anywhere.
    pub hole_probability: f64,
    /// Probability that a pixel next to a depth edge has no depth.
    pub edge_hole_probability: f64,
    /// Probability that a pixel next to a depth edge is a flying pixel.
    pub flying_probability: f64,
    /// Depth jump, as a fraction of the depth, that counts as an edge.
    pub edge_jump_fraction: f64,
    /// Nearest measurable depth, metres (D435 at 848 x 480: about 0.28).
    pub min_range_m: f64,
    /// Farthest reported depth, metres.
    pub max_range_m: f64,
}

impl Default for DepthNoise {
    fn default() -> Self {
        Self::d435()
    }
}

impl DepthNoise {
    /// The D435 model described in the module documentation.
    pub fn d435() -> Self {
        Self {
            baseline_m: 0.050,
            focal_px: 424.0,
            subpixel: 0.08,
            hole_probability: 0.01,
            edge_hole_probability: 0.2,
            flying_probability: 0.3,
            edge_jump_fraction: 0.02,
            min_range_m: 0.28,
            max_range_m: 10.0,
        }
    }

    /// No noise at all: exact depths (still quantised by the depth unit when written as z16).
    pub fn none() -> Self {
        Self {
            subpixel: 0.0,
            hole_probability: 0.0,
            edge_hole_probability: 0.0,
            flying_probability: 0.0,
            ..Self::d435()
        }
    }

    /// RMS depth error at depth `depth_m`, metres.
    #[inline]
    pub fn sigma_m(&self, depth_m: f64) -> f64 {
        depth_m * depth_m * self.subpixel / (self.focal_px * self.baseline_m)
    }

    /// Checks every parameter is finite and in range; returns the first offending field.
    pub fn validate(&self) -> Option<&'static str> {
        let prob = |p: f64| (0.0..=1.0).contains(&p);
        if !(self.baseline_m.is_finite() && self.baseline_m > 0.0) {
            Some("baseline_m")
        } else if !(self.focal_px.is_finite() && self.focal_px > 0.0) {
            Some("focal_px")
        } else if !(self.subpixel.is_finite() && self.subpixel >= 0.0) {
            Some("subpixel")
        } else if !prob(self.hole_probability) {
            Some("hole_probability")
        } else if !prob(self.edge_hole_probability) {
            Some("edge_hole_probability")
        } else if !prob(self.flying_probability) {
            Some("flying_probability")
        } else if !(self.edge_jump_fraction.is_finite() && self.edge_jump_fraction > 0.0) {
            Some("edge_jump_fraction")
        } else if !(self.min_range_m.is_finite()
            && self.min_range_m >= 0.0
            && self.max_range_m > self.min_range_m)
        {
            Some("min_range_m / max_range_m")
        } else {
            None
        }
    }
}
