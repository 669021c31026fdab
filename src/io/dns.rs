//! The DNS of Moser, Kim & Mansour (1999) at Re_tau = 587 (`data/dns-channel-retau590`,
//! embedded): the mean velocity and the Reynolds stresses in wall units, laid beside the
//! GLM channel's profiles.

const MEANS: &str = include_str!("../../data/dns-channel-retau590/chan590.means");
const STRESS: &str = include_str!("../../data/dns-channel-retau590/chan590.reystress");

/// One DNS profile point in wall units (lower half; `y_over_e` = y/h of the DNS).
#[derive(Clone, Copy, Debug)]
pub struct DnsPoint {
    pub y_over_e: f64,
    pub y_plus: f64,
    pub u_plus: f64,
    /// `<u'u'>+, <v'v'>+, <w'w'>+, <u'v'>+`.
    pub uu: f64,
    pub vv: f64,
    pub ww: f64,
    pub uv: f64,
}

/// Re_tau of the DNS.
pub const RE_TAU: f64 = 587.19;

fn rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            l.split_whitespace()
                .filter_map(|v| v.parse().ok())
                .collect()
        })
        .collect()
}

/// The DNS profile from the wall to the centreline.
pub fn channel_590() -> Vec<DnsPoint> {
    rows(MEANS)
        .iter()
        .zip(rows(STRESS))
        .map(|(m, r)| DnsPoint {
            y_over_e: m[0],
            y_plus: m[1],
            u_plus: m[2],
            uu: r[2],
            vv: r[3],
            ww: r[4],
            uv: r[5],
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn dns_profile_is_whole_and_in_wall_units() {
        let d = super::channel_590();
        assert_eq!(d.len(), 129);
        let last = d.last().unwrap();
        assert!((last.y_over_e - 1.0).abs() < 1e-6 && (last.y_plus - 587.19).abs() < 0.1);
        // -<u'v'>+ follows the total stress 1 - y/e away from the wall.
        let p = d.iter().find(|p| p.y_plus > 150.0).unwrap();
        assert!((-p.uv - (1.0 - p.y_over_e)).abs() < 0.05, "{p:?}");
    }
}
