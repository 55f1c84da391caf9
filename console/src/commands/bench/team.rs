//! `murmur bench team`: team orders through the console's own session on the simulated
//! fleet, from random starts, per trial:
//!
//! - `all, spread out` with 5 robots: seconds until every robot is within 0.25 m of its own
//!   place, collisions on the way, and the total distance of the assignment against the
//!   least possible (every distinct choice of places, tried);
//! - `robots 1-4, line up along the north edge`: the spacing error of where they stand;
//! - a three-leg sequence and a three-lap patrol: legs reached.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{positions, taken};
use crate::commands::console::session;
use crate::operator::launch::{self, Loaded};
use crate::operator::{FleetBackend, Session, SimFleet, Unsure};
use murmur_pipeline::batch::colliding_pairs;

/// Options of `murmur bench team`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A checkpoint directory or a training run directory (a stage whose output is a goal).
    #[arg(long)]
    pub checkpoint: std::path::PathBuf,
    /// Trials of each order.
    #[arg(long, default_value_t = 10)]
    pub trials: usize,
    /// Seed of the starts and the simulator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Closer than this is a collision, metres.
const COLLISION: f64 = 0.4;
/// Within this of its spot a robot has arrived, metres.
const ARRIVED: f64 = 0.25;

/// Run the benchmark and print its numbers.
pub fn run(args: &Args, registry: &murmur_policy_api::host::Registry) -> anyhow::Result<()> {
    anyhow::ensure!((1..=1000).contains(&args.trials), "--trials must be 1 to 1000");
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let open = |n: usize, seed: u64, rng: &mut ChaCha8Rng| -> anyhow::Result<Session> {
        let loaded = launch::load(registry, &args.checkpoint, launch::Flags::default())?;
        fleet_session(loaded, n, seed, rng)
    };
    let (mut times, mut spread_hits, mut excess, mut all_in) = (Vec::new(), 0, 0.0f64, 0);
    let (mut spacing, mut legs, mut laps) = (Vec::new(), (0, 0), (0, 0));
    for t in 0..args.trials {
        let seed = args.seed + t as u64;
        let mut s = open(5, seed, &mut rng)?;
        let (secs, hits, extra) = spread_out(&mut s)?;
        all_in += usize::from(secs.is_some());
        times.extend(secs);
        spread_hits += hits;
        excess = excess.max(extra);
        let mut s = open(4, seed, &mut rng)?;
        spacing.push(line_up(&mut s)?);
        let mut s = open(2, seed, &mut rng)?;
        let (l, p) = sequences(&mut s)?;
        legs = (legs.0 + l.0, legs.1 + l.1);
        laps = (laps.0 + p.0, laps.1 + p.1);
    }
    times.sort_by(f64::total_cmp);
    let worst = times.last().copied().unwrap_or(f64::NAN);
    println!(
        "spread out, 5 robots: {all_in} / {} trials with every robot at its own place within {ARRIVED} m (slowest {worst:.0} s); {spread_hits} collisions; total distance at most {:.1} % above the least",
        args.trials,
        excess * 100.0
    );
    spacing.sort_by(f64::total_cmp);
    println!(
        "line up, 4 robots on the north edge: largest spacing error per trial p50 {:.3} m, worst {:.3} m",
        super::quantile(&spacing, 0.5),
        spacing.last().copied().unwrap_or(f64::NAN)
    );
    println!(
        "sequence of 3 legs: {} / {} legs reached; patrol of 3 laps: {} / {} legs reached",
        legs.0, legs.1, laps.0, laps.1
    );
    Ok(())
}

fn fleet_session(
    loaded: Loaded,
    n: usize,
    seed: u64,
    rng: &mut ChaCha8Rng,
) -> anyhow::Result<Session> {
    let mut fleet = SimFleet::new(&loaded.robot, n, seed)?;
    let half = loaded.robot.arena.half() - 0.4;
    let mut at: Vec<[f64; 2]> = Vec::new();
    while at.len() < n {
        let p = [rng.gen_range(-half..half), rng.gen_range(-half..half)];
        if at.iter().all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > 0.6) {
            at.push(p);
        }
    }
    fleet.place(&at)?;
    let boxed: Box<dyn FleetBackend> = Box::new(fleet);
    Ok(session(boxed, loaded, Unsure::Refuse, seed))
}

/// Seconds until all are at their spots (`None`: not within 40 s), collisions, and how far
/// the assignment's total distance is above the least.
fn spread_out(s: &mut Session) -> anyhow::Result<(Option<f64>, usize, f64)> {
    let starts = positions(s)?;
    taken(&s.submit("all, spread out").0)?;
    let goals: Vec<[f64; 2]> =
        s.view().robots.iter().filter_map(|r| r.task.as_ref().map(|t| t.1)).collect();
    let places: Vec<[f64; 2]> = s.site_places().iter().map(|(_, g)| *g).collect();
    let chosen: f64 = starts.iter().zip(&goals).map(|(a, b)| dist(*a, *b)).sum();
    let least = least_total(&starts, &places);
    let (mut hits, mut done) = (0, None);
    for k in 1..=40 {
        s.tick(1.0);
        let p = positions(s)?;
        hits += colliding_pairs(&p, COLLISION);
        if done.is_none() && p.iter().zip(&goals).all(|(a, g)| dist(*a, *g) < ARRIVED) {
            done = Some(k as f64);
        }
    }
    Ok((done, hits, chosen / least.max(1e-9) - 1.0))
}

/// The largest error of the spacing between neighbours after 40 s, metres.
fn line_up(s: &mut Session) -> anyhow::Result<f64> {
    taken(&s.submit("robots 1-4, line up along the north edge").0)?;
    let goals: Vec<[f64; 2]> =
        s.view().robots.iter().filter_map(|r| r.task.as_ref().map(|t| t.1)).collect();
    for _ in 0..40 {
        s.tick(1.0);
    }
    let mut at = positions(s)?;
    let mut want = goals;
    at.sort_by(|a, b| a[1].total_cmp(&b[1]));
    want.sort_by(|a, b| a[1].total_cmp(&b[1]));
    let gaps = |v: &[[f64; 2]]| v.windows(2).map(|w| dist(w[0], w[1])).collect::<Vec<f64>>();
    Ok(gaps(&at).iter().zip(gaps(&want)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max))
}

/// (legs reached, legs) of a three-leg sequence, and of three patrol laps.
fn sequences(s: &mut Session) -> anyhow::Result<((usize, usize), (usize, usize))> {
    taken(&s.submit("robot 1, go to the NE corner, then the SW corner, then 0.5, -0.5").0)?;
    taken(&s.submit("robot 2, patrol between the NW corner and the SE corner").0)?;
    let (mut seq, mut patrol) = (0, 0);
    for _ in 0..240 {
        for n in s.tick(1.0) {
            if n.text.starts_with("robot 1 reached") {
                seq += 1;
            }
            if n.text.starts_with("robot 2 reached") && patrol < 6 {
                patrol += 1;
            }
        }
        if seq == 3 && patrol == 6 {
            break;
        }
    }
    Ok(((seq, 3), (patrol, 6)))
}

/// The least total distance from robots to distinct places, over every choice (brute force:
/// the check on the matching).
fn least_total(robots: &[[f64; 2]], places: &[[f64; 2]]) -> f64 {
    fn go(k: usize, robots: &[[f64; 2]], places: &[[f64; 2]], used: &mut Vec<bool>) -> f64 {
        if k == robots.len() {
            return 0.0;
        }
        let mut best = f64::INFINITY;
        for j in 0..places.len() {
            if !used[j] {
                used[j] = true;
                best = best.min(dist(robots[k], places[j]) + go(k + 1, robots, places, used));
                used[j] = false;
            }
        }
        best
    }
    go(0, robots, places, &mut vec![false; places.len()])
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}
