//! The fixed input stage of the Actor (and of the Critics): an optional clamp of the LiDAR
//! sectors, per-feature scaling, then either direct encoding or splitting the two signed
//! features into non-negative channel pairs.
//!
//! Observation layout (24 values, raw units): `[0..20)` LiDAR sector distances (m, right to
//! left), `20` distance to goal (m), `21` heading error (rad, [−π, π]), `22` previous v
//! ([0, 1]), `23` previous ω ([−1, 1]). With an observation history of `k` scans
//! ([`obs_dim`]), the sectors of the `k` earlier scans follow, the latest first
//! (`[24..44)` one scan back, `[44..64)` two back, …), scaled and clamped as the present ones.

/// Width of an observation without history.
pub const OBS_DIM: usize = 24;
/// The LiDAR sector distances in an observation.
pub const LIDAR: std::ops::Range<usize> = 0..20;
/// LiDAR sectors per scan.
pub const SECTORS: usize = LIDAR.end - LIDAR.start;

/// Width of an observation that carries the sectors of `history` earlier scans.
pub fn obs_dim(history: usize) -> usize {
    OBS_DIM + history * SECTORS
}

/// The feature whose scale and clamp apply at index `i` of an observation: itself in the
/// first 24, the matching present-scan sector in the history.
fn feature(i: usize) -> usize {
    if i < OBS_DIM {
        i
    } else {
        LIDAR.start + (i - OBS_DIM) % SECTORS
    }
}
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

/// The default scaling for LiDAR readings clamped at `clip` metres: sectors ÷ `clip` (so they
/// lie in (0, 1]), everything else as [`default_input_scale`].
pub fn clipped_input_scale(clip: f32) -> Vec<f32> {
    let mut s = default_input_scale();
    s[LIDAR].fill(1.0 / clip);
    s
}

/// One raw observation row (24 values, or more with history: see [`obs_dim`]) through the
/// fixed scaling: each LiDAR sector clamped to at most `lidar_clip` metres (if given), then
/// every value times its `scale` factor (24 factors; earlier scans take the sectors').
///
/// Why the clamp: with W ≥ 0 and no biases a neuron's current is a positive sum over
/// sectors, and unclamped readings (up to 10 m) let the far, irrelevant part of the room
/// dominate it; clamped, the whole input range describes the near field a collision needs.
pub fn scale_row(obs: &[f32], scale: &[f32], lidar_clip: Option<f32>, out: &mut [f32]) {
    for (i, (r, &v)) in out.iter_mut().zip(obs).enumerate() {
        let f = feature(i);
        let v = match lidar_clip {
            Some(c) if LIDAR.contains(&f) => v.min(c),
            _ => v,
        };
        *r = v * scale[f];
    }
}

/// Width of the network input for `encoding` with `history` earlier scans: the encoding's
/// own width, then the earlier scans' sectors.
pub fn input_dim(encoding: InputEncoding, history: usize) -> usize {
    encoding.input_dim() + history * SECTORS
}

/// Scales (see [`scale_row`]) and encodes `batch` observations (`[batch, obs_dim(history)]`)
/// into `x` (`[batch, input_dim(encoding, history)]`). The earlier scans' sectors go after
/// the encoding's own values, scaled as the present sectors.
pub fn encode(
    obs: &[f32],
    batch: usize,
    scale: &[f32],
    lidar_clip: Option<f32>,
    encoding: InputEncoding,
    history: usize,
    x: &mut [f32],
) {
    let (od, width) = (obs_dim(history), input_dim(encoding, history));
    let base = encoding.input_dim();
    assert_eq!(
        obs.len(),
        batch * od,
        "encode: observations are not [batch, obs_dim]"
    );
    assert_eq!(
        x.len(),
        batch * width,
        "encode: output is not [batch, input_dim]"
    );
    assert_eq!(scale.len(), OBS_DIM, "encode: scale must have 24 values");
    for (o, row) in obs.chunks_exact(od).zip(x.chunks_exact_mut(width)) {
        scale_row(&o[..OBS_DIM], scale, lidar_clip, &mut row[..OBS_DIM]);
        if encoding == InputEncoding::SplitSigned {
            let (h, w) = (row[HEADING], row[OMEGA]);
            row[HEADING] = h.max(0.0);
            row[OMEGA] = w.max(0.0);
            row[OBS_DIM] = (-h).max(0.0);
            row[OBS_DIM + 1] = (-w).max(0.0);
        }
        for (i, (r, &v)) in row[base..].iter_mut().zip(&o[OBS_DIM..]).enumerate() {
            let f = LIDAR.start + i % SECTORS;
            *r = lidar_clip.map_or(v, |c| v.min(c)) * scale[f];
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
            None,
            InputEncoding::SplitSigned,
            0,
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
            None,
            InputEncoding::Direct,
            0,
            &mut d,
        );
        assert!((d[HEADING] + 0.5).abs() < 1e-6);
    }

    #[test]
    fn lidar_clip_clamps_only_the_sectors() {
        // 0.5 m, 3 m and 10 m readings clamped at 2 m and scaled by 1/2 m: 0.25, 1, 1.
        let mut obs = vec![10.0; OBS_DIM];
        obs[0] = 0.5;
        obs[1] = 3.0;
        obs[20] = 7.0; // distance to goal: never clamped
        obs[HEADING] = 3.0;
        let mut x = vec![0.0; OBS_DIM];
        encode(
            &obs,
            1,
            &clipped_input_scale(2.0),
            Some(2.0),
            InputEncoding::Direct,
            0,
            &mut x,
        );
        assert_eq!((x[0], x[1], x[19]), (0.25, 1.0, 1.0));
        assert!((x[20] - 0.7).abs() < 1e-6, "{}", x[20]);
        assert!((x[HEADING] - 3.0 / std::f32::consts::PI).abs() < 1e-6);
        // Without the clamp the same scale passes 3 m through as 1.5.
        encode(
            &obs,
            1,
            &clipped_input_scale(2.0),
            None,
            InputEncoding::Direct,
            0,
            &mut x,
        );
        assert_eq!((x[0], x[1], x[19]), (0.25, 1.5, 5.0));
    }

    #[test]
    fn history_sectors_follow_the_encoding_scaled_as_the_present_ones() {
        // Two earlier scans: 0.5 m everywhere one back, 3 m two back; clamp 2 m, scale 1/2 m.
        let mut obs = vec![1.0; obs_dim(2)];
        assert_eq!(obs.len(), 64);
        obs[24..44].fill(0.5);
        obs[44..64].fill(3.0);
        obs[HEADING] = -1.0;
        let mut x = vec![0.0; input_dim(InputEncoding::SplitSigned, 2)];
        assert_eq!(x.len(), 66);
        encode(
            &obs,
            1,
            &clipped_input_scale(2.0),
            Some(2.0),
            InputEncoding::SplitSigned,
            2,
            &mut x,
        );
        // The split-signed pair sits at 24, 25 as without history; the scans follow.
        assert!(
            (x[24] - 1.0 / std::f32::consts::PI).abs() < 1e-6,
            "{}",
            x[24]
        );
        assert_eq!(x[25], 0.0);
        assert!(x[26..46].iter().all(|&v| v == 0.25), "{:?}", &x[26..46]);
        assert!(x[46..66].iter().all(|&v| v == 1.0), "{:?}", &x[46..66]);
        // scale_row on the whole row treats the history the same way.
        let mut row = vec![0.0; 64];
        scale_row(&obs, &clipped_input_scale(2.0), Some(2.0), &mut row);
        assert_eq!((row[24], row[43], row[44], row[63]), (0.25, 0.25, 1.0, 1.0));
        assert!(
            (row[20] - 0.1).abs() < 1e-7,
            "goal distance is never clamped"
        );
    }
}
