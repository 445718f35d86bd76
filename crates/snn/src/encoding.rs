//! The fixed input stage of the Actor: per-feature scaling, then either direct encoding or
//! splitting the two signed features into non-negative channel pairs.
//!
//! Observation layout (24 values, raw units): `[0..20)` LiDAR sector distances (m, right to
//! left), `20` distance to goal (m), `21` heading error (rad, [−π, π]), `22` previous v
//! ([0, 1]), `23` previous ω ([−1, 1]).

/// Width of an observation.
pub const OBS_DIM: usize = 24;
/// Index of the heading error in an observation.
pub const HEADING: usize = 21;
/// Index of the previous angular velocity ω in an observation.
pub const OMEGA: usize = 23;

/// How the scaled observation is presented to `fc1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputEncoding {
    /// The 24 scaled values as they are (input width 24).
    Direct,
    /// Input width 26: the 24 scaled values with heading error and ω replaced by their positive
    /// parts, then the two negative parts appended:
    /// `[x₀..x₂₀, max(x₂₁,0), x₂₂, max(x₂₃,0), max(−x₂₁,0), max(−x₂₃,0)]`. Every input is then
    /// non-negative, as optical intensities are.
    SplitSigned,
}

impl InputEncoding {
    /// Width of the network input under this encoding.
    pub fn input_dim(self) -> usize {
        match self {
            InputEncoding::Direct => OBS_DIM,
            InputEncoding::SplitSigned => OBS_DIM + 2,
        }
    }

    /// The name used in model files: `"direct"` or `"split-signed"`.
    pub fn name(self) -> &'static str {
        match self {
            InputEncoding::Direct => "direct",
            InputEncoding::SplitSigned => "split-signed",
        }
    }

    /// The encoding called `name`, if known.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "direct" => Some(InputEncoding::Direct),
            "split-signed" => Some(InputEncoding::SplitSigned),
            _ => None,
        }
    }
}

/// The default fixed scaling: LiDAR and goal distance ÷ 10 m, heading ÷ π, v and ω as they
/// are, so every scaled feature lies in [−1, 1] and layer 1 does not start saturated.
pub fn default_input_scale() -> Vec<f32> {
    let mut s = vec![0.1; OBS_DIM];
    s[HEADING] = 1.0 / std::f32::consts::PI;
    s[22] = 1.0;
    s[OMEGA] = 1.0;
    s
}

/// Scales and encodes `batch` observations (`[batch, 24]`) into `x` (`[batch, input_dim]`).
pub fn encode(obs: &[f32], batch: usize, scale: &[f32], encoding: InputEncoding, x: &mut [f32]) {
    let width = encoding.input_dim();
    assert_eq!(
        obs.len(),
        batch * OBS_DIM,
        "encode: observations are not [batch, 24]"
    );
    assert_eq!(
        x.len(),
        batch * width,
        "encode: output is not [batch, input_dim]"
    );
    assert_eq!(scale.len(), OBS_DIM, "encode: scale must have 24 values");
    for (o, row) in obs.chunks_exact(OBS_DIM).zip(x.chunks_exact_mut(width)) {
        for ((r, &v), &s) in row.iter_mut().zip(o).zip(scale) {
            *r = v * s;
        }
        if encoding == InputEncoding::SplitSigned {
            let (h, w) = (row[HEADING], row[OMEGA]);
            row[HEADING] = h.max(0.0);
            row[OMEGA] = w.max(0.0);
            row[OBS_DIM] = (-h).max(0.0);
            row[OBS_DIM + 1] = (-w).max(0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_signed_puts_each_sign_on_its_own_channel() {
        let mut obs = vec![1.0; OBS_DIM];
        obs[HEADING] = -std::f32::consts::FRAC_PI_2;
        obs[OMEGA] = 0.5;
        let mut x = vec![0.0; 26];
        encode(
            &obs,
            1,
            &default_input_scale(),
            InputEncoding::SplitSigned,
            &mut x,
        );
        assert!((x[0] - 0.1).abs() < 1e-7 && (x[20] - 0.1).abs() < 1e-7);
        assert_eq!((x[HEADING], x[22], x[OMEGA]), (0.0, 1.0, 0.5));
        assert!((x[24] - 0.5).abs() < 1e-6, "{}", x[24]);
        assert_eq!(x[25], 0.0);
        let mut d = vec![0.0; 24];
        encode(
            &obs,
            1,
            &default_input_scale(),
            InputEncoding::Direct,
            &mut d,
        );
        assert!((d[HEADING] + 0.5).abs() < 1e-6);
    }
}
