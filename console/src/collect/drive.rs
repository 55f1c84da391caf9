//! Random driving: at each tick read the state, send a uniformly random action, wait one
//! period, and record `<s, a_executed, s'>`. Consecutive rows share states (`s'` of one row is
//! `s` of the next), as on a real robot.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::CollectLink;
use murmur_dataset::actions;
use murmur_dataset::{DatasetWriter, Transition};

/// How long and how fast to drive.
#[derive(Debug, Clone, Copy)]
pub struct DriveOptions {
    /// Transitions to record.
    pub steps: usize,
    /// Transitions per second.
    pub rate_hz: f64,
}

/// Drive `link` randomly and append every transition to `out`; `tick` is called after each
/// row (for a progress bar). The robot is stopped at the end, also on error.
pub fn drive(
    link: &mut dyn CollectLink,
    out: &mut DatasetWriter,
    opts: DriveOptions,
    rng: &mut ChaCha8Rng,
    tick: &mut dyn FnMut(usize),
) -> anyhow::Result<usize> {
    let result = drive_inner(link, out, opts, rng, tick);
    let stopped = link.stop();
    let n = result?;
    stopped?;
    Ok(n)
}

fn drive_inner(
    link: &mut dyn CollectLink,
    out: &mut DatasetWriter,
    opts: DriveOptions,
    rng: &mut ChaCha8Rng,
    tick: &mut dyn FnMut(usize),
) -> anyhow::Result<usize> {
    let period = 1.0 / opts.rate_hz;
    let mut s = link.state()?;
    for i in 0..opts.steps {
        let wanted = rng.gen_range(0..actions::COUNT);
        let v = actions::velocity(wanted).unwrap_or([0.0, 0.0]);
        let sent = link.send(v)?;
        link.wait(period)?;
        let next = link.state()?;
        let a = actions::nearest(sent) as u8;
        out.push(&Transition { t: i as f64 * period, s, a, next })?;
        s = next;
        tick(i + 1);
    }
    Ok(opts.steps)
}
