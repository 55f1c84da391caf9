//! `murmur bench follow`: how well `follow robot N` keeps behind a moving robot, through the
//! console's own session on the simulated fleet. Robot 2 is told `follow robot 1` once; robot
//! 1 is then sent leg after leg to random points at least a metre away. Per leg: the
//! distance between the two 10 s after the leg starts and at its end; per policy period:
//! whether the two centres are closer than the collision radius. Both robots drive at most
//! the same speed, so while the leader drives the follower trails by about what the leader
//! covers in one period besides the distance it keeps.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{positions, quantile, taken};
use crate::commands::console::session;
use crate::operator::launch;
use crate::operator::{SimFleet, Unsure};

/// Options of `murmur bench follow`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A checkpoint directory or a training run directory (a stage whose output is a goal).
    #[arg(long)]
    pub checkpoint: std::path::PathBuf,
    /// Legs the leader drives.
    #[arg(long, default_value_t = 20)]
    pub legs: usize,
    /// Seconds per leg.
    #[arg(long, default_value_t = 20.0)]
    pub leg_seconds: f64,
    /// Seed of the fleet, the legs and acting.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The safety layer's clearance, metres (0: off; default: the checkpoint's).
    #[arg(long, value_parser = murmur_bridge::numbers::clearance_m)]
    pub shield: Option<f64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The follower should be this close to the leader 10 s into a leg, metres.
const CLOSE_WITHIN: f64 = 0.6;
/// When that is measured, seconds into a leg.
const CLOSE_AT: f64 = 10.0;
/// Closer than this is a collision, metres (the pipeline's collision radius).
const COLLISION: f64 = 0.4;

/// Run the benchmark and print its numbers.
pub fn run(args: &Args, registry: &murmur_policy_api::host::Registry) -> anyhow::Result<()> {
    anyhow::ensure!(args.legs > 0, "--legs must be at least 1");
    anyhow::ensure!(
        (CLOSE_AT..=600.0).contains(&args.leg_seconds),
        "--leg-seconds must be {CLOSE_AT} to 600"
    );
    let flags = launch::Flags { shield: args.shield, ..launch::Flags::default() };
    let loaded = launch::load(registry, &args.checkpoint, flags)?;
    let (period, limit) = (loaded.period, loaded.robot.arena.half() - 0.5);
    let fleet = Box::new(SimFleet::new(&loaded.robot, 2, args.seed)?);
    let mut s = session(fleet, loaded, Unsure::Refuse, args.seed);
    taken(&s.submit("robot 2, follow robot 1").0)?;
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let (mut at_ten, mut at_end, mut steps, mut close_steps, mut nearest) =
        (Vec::new(), Vec::new(), 0, 0, f64::INFINITY);
    for _ in 0..args.legs {
        let leader = positions(&s)?[0];
        let goal = loop {
            let g = [rng.gen_range(-limit..limit), rng.gen_range(-limit..limit)];
            if (g[0] - leader[0]).hypot(g[1] - leader[1]) >= 1.0 {
                break g;
            }
        };
        taken(&s.submit(&format!("robot 1, go to {:.2}, {:.2}", goal[0], goal[1])).0)?;
        let periods = (args.leg_seconds / period).round() as usize;
        for k in 1..=periods {
            s.tick(period);
            let d = gap(&s)?;
            steps += 1;
            close_steps += usize::from(d < COLLISION);
            nearest = nearest.min(d);
            if (k as f64 * period - CLOSE_AT).abs() < period / 2.0 {
                at_ten.push(d);
            }
            if k == periods {
                at_end.push(d);
            }
        }
    }
    at_end.sort_by(f64::total_cmp);
    let end_p50 = quantile(&at_end, 0.5);
    at_ten.sort_by(f64::total_cmp);
    let within = at_ten.iter().filter(|d| **d <= CLOSE_WITHIN).count();
    let apart = 1.0 - close_steps as f64 / steps.max(1) as f64;
    let (p50, p90) = (quantile(&at_ten, 0.5), quantile(&at_ten, 0.9));
    if args.json {
        let v = serde_json::json!({"legs": args.legs, "within_0_6_m_at_10_s": within,
            "gap_at_10_s_p50_m": p50, "gap_at_10_s_p90_m": p90, "steps": steps,
            "gap_at_leg_end_p50_m": end_p50, "steps_apart_share": apart, "nearest_m": nearest});
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "follow: {within} / {} legs within {CLOSE_WITHIN} m of the leader {CLOSE_AT:.0} s after it started (gap p50 {p50:.2} m, p90 {p90:.2} m; at the leg's end, {:.0} s, p50 {end_p50:.2} m); {:.1} % of {steps} periods at least {COLLISION} m apart (nearest {nearest:.2} m)",
            args.legs,
            args.leg_seconds,
            apart * 100.0
        );
    }
    Ok(())
}

/// Centre-to-centre distance of the two robots.
fn gap(s: &crate::operator::Session) -> anyhow::Result<f64> {
    let p = positions(s)?;
    Ok((p[0][0] - p[1][0]).hypot(p[0][1] - p[1][1]))
}
