//! Marching to output times: steps of at most `dt`, the last one before an output time
//! shortened so that the output time is hit exactly.

/// Advance `*t` to `t_out` by calls `step(t, h)` with `h <= dt`; returns the steps taken.
/// On an error `*t` stays at the start of the failed step.
pub fn march<E>(
    t: &mut f64,
    t_out: f64,
    dt: f64,
    mut step: impl FnMut(f64, f64) -> Result<(), E>,
) -> Result<u64, E> {
    let mut n = 0;
    while t_out - *t > 1e-9 * dt {
        let h = dt.min(t_out - *t);
        step(*t, h)?;
        *t = if t_out - (*t + h) < 1e-9 * dt {
            t_out
        } else {
            *t + h
        };
        n += 1;
    }
    Ok(n)
}

/// The steps [`march`] takes to reach every output time from 0 with steps of at most `dt`
/// (what `check` reports and a progress bar counts).
pub fn step_count(outputs: &[f64], dt: f64) -> u64 {
    let mut t = 0.0;
    let mut total = 0u64;
    for &t_out in outputs {
        let estimate = (t_out - t) / dt;
        if !estimate.is_finite() || estimate > 1e7 {
            // Too many to walk (what `check` prints for a run of years): the count the
            // loop would give to within the rounding of `t`.
            total =
                total.saturating_add((estimate.max(0.0) - 1e-9).ceil().min(u64::MAX as f64) as u64);
            t = t_out;
        } else {
            total += march::<()>(&mut t, t_out, dt, |_, _| Ok(())).expect("no error");
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::march;

    /// Beyond 10^7 steps the count is arithmetic (what `check` prints for a run of years,
    /// at once); below, the loop's own count, which the arithmetic matches to one step.
    #[test]
    fn step_count_is_immediate_for_huge_runs() {
        use super::step_count;
        assert_eq!(step_count(&[1.0, 2.0], 0.3), 8);
        // Walked: the rounding of `t` over 10^7 additions costs one extra short step.
        assert_eq!(step_count(&[1.0], 1e-7), 10_000_001);
        // Arithmetic just past the switch, against the loop itself.
        let mut t = 0.0;
        let walked = march::<()>(&mut t, 1.0, 0.99e-7, |_, _| Ok(())).unwrap();
        assert!(
            step_count(&[1.0], 0.99e-7).abs_diff(walked) <= 1,
            "{walked}"
        );
        assert_eq!(step_count(&[1.0], 1e-9), 1_000_000_000);
        assert_eq!(step_count(&[1e300], 1e-300), u64::MAX);
    }

    #[test]
    fn lands_exactly_on_output_times() {
        let mut t = 0.0;
        let mut hs = Vec::new();
        let n = march::<()>(&mut t, 1.0, 0.3, |_, h| {
            hs.push(h);
            Ok(())
        })
        .unwrap();
        assert_eq!((n, t), (4, 1.0));
        assert!((hs[3] - 0.1).abs() < 1e-15);
        // Already there: no step.
        assert_eq!(march::<()>(&mut t, 1.0, 0.3, |_, _| Ok(())).unwrap(), 0);
        // An error leaves t at the start of the failed step.
        let r = march(
            &mut t,
            2.0,
            0.3,
            |s, _| if s > 1.5 { Err(s) } else { Ok(()) },
        );
        assert!(r.is_err() && (t - 1.6).abs() < 1e-12);
    }
}
