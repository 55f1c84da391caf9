//! `murmur bench preview`: how long the console's plan takes and how well it predicts. For
//! each trial, robots at random places are sent to distinct catalogue places; the plan is
//! rolled forward (timed), then the same tasks are driven in the noisy robot simulator with
//! the console's Boltzmann acting, and each robot's predicted last position is compared with
//! where it actually is at that time. One policy call for the same robots is timed in the
//! same run as the baseline.

use std::time::Instant;

use anyhow::Context;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::quantile;
use crate::operator::control::{act, borrowed};
use crate::operator::fleet::{FleetBackend, SimFleet, State};
use crate::operator::launch::{self, Loaded};
use crate::operator::preview::{plan, Plan, PlanSettings};
use crate::operator::session::PLAN_SAMPLES;
use murmur_pipeline::policy::boltzmann;

/// Options of `murmur bench preview`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A checkpoint directory or a training run directory.
    #[arg(long)]
    pub checkpoint: std::path::PathBuf,
    /// Robots per trial.
    #[arg(long, default_value_t = 5)]
    pub robots: usize,
    /// Trials.
    #[arg(long, default_value_t = 20)]
    pub trials: usize,
    /// Seed of the starts, the places drawn and the simulator's noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// A prediction this close to where the robot is counts as right, metres.
const RIGHT_WITHIN: f64 = 0.2;
/// How far ahead the plan looks, and how long a trial drives at most, seconds.
const HORIZON: f64 = 40.0;

/// Run the benchmark and print its numbers.
pub fn run(args: &Args, registry: &murmur_policy_api::host::Registry) -> anyhow::Result<()> {
    anyhow::ensure!(args.trials > 0, "--trials must be at least 1");
    let mut loaded = launch::load(registry, &args.checkpoint, launch::Flags::default())?;
    anyhow::ensure!(
        (1..=loaded.places.len()).contains(&args.robots),
        "--robots must be 1 to {} (one distinct place each), got {}",
        loaded.places.len(),
        args.robots
    );
    let tasks = place_tasks(&mut loaded)?;
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let (mut plan_ms, mut call_ms, mut errors) = (Vec::new(), Vec::new(), Vec::new());
    for trial in 0..args.trials {
        let mut chosen: Vec<usize> = (0..tasks.len()).collect();
        chosen.shuffle(&mut rng);
        let goals: Vec<Option<(Vec<f32>, [f64; 2])>> =
            chosen[..args.robots].iter().map(|&i| Some(tasks[i].clone())).collect();
        let mut fleet = SimFleet::new(&loaded.robot, args.robots, args.seed + trial as u64)?;
        scatter(&mut fleet, &loaded, &mut rng)?;
        let states = fleet.states();
        let set = settings(&loaded);
        let t = Instant::now();
        let predicted = plan(&states, &goals, &mut loaded.policy, &loaded.robot, set)?;
        plan_ms.push(t.elapsed().as_secs_f64() * 1e3);
        call_ms.push(one_call_ms(&mut loaded, &states, &goals)?);
        errors.extend(drive_and_compare(&mut fleet, &mut loaded, &goals, &predicted, &mut rng)?);
    }
    report(args, &mut plan_ms, &mut call_ms, &mut errors)
}

/// Each catalogue place as the console understands "go to the <place>": its task vector
/// and goal.
fn place_tasks(loaded: &mut Loaded) -> anyhow::Result<Vec<(Vec<f32>, [f64; 2])>> {
    let names: Vec<String> = loaded.places.iter().map(|(n, _)| n.clone()).collect();
    names
        .iter()
        .map(|n| {
            let u = loaded.interpreter.understand(&format!("go to the {n}"))?;
            Ok((u.vector, u.goal))
        })
        .collect()
}

/// Move the fleet's robots to random places inside the arena, a collision radius apart.
fn scatter(fleet: &mut SimFleet, loaded: &Loaded, rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
    let half = loaded.robot.arena.half() - 2.0 * loaded.robot.radius;
    let mut at: Vec<[f64; 2]> = Vec::new();
    while at.len() < fleet.names().len() {
        let p = [rng.gen_range(-half..half), rng.gen_range(-half..half)];
        if at.iter().all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > 0.5) {
            at.push(p);
        }
    }
    fleet.place(&at).context("placing the robots")
}

fn settings(loaded: &Loaded) -> PlanSettings {
    PlanSettings {
        period: loaded.period,
        horizon: HORIZON,
        arrive_distance: loaded.arrive_distance,
        near_distance: 0.4,
        samples: PLAN_SAMPLES,
        tau: loaded.tau,
        shield: loaded.shield,
    }
}

/// One policy call for the same robots: the baseline the plan's time is a multiple of.
fn one_call_ms(
    loaded: &mut Loaded,
    states: &[Option<State>],
    goals: &[Option<(Vec<f32>, [f64; 2])>],
) -> anyhow::Result<f64> {
    let tasks = borrowed(goals);
    let t = Instant::now();
    act(
        &tasks,
        states,
        &mut loaded.policy,
        |q| boltzmann(q, 0.0, &mut ChaCha8Rng::seed_from_u64(0)),
        loaded.shield.as_ref(),
    )?;
    Ok(t.elapsed().as_secs_f64() * 1e3)
}

/// Drive `goals` with the console's acting until every robot has arrived (or the plan's
/// horizon), and return each robot's distance from its predicted last position.
fn drive_and_compare(
    fleet: &mut SimFleet,
    loaded: &mut Loaded,
    goals: &[Option<(Vec<f32>, [f64; 2])>],
    predicted: &Plan,
    rng: &mut ChaCha8Rng,
) -> anyhow::Result<Vec<f64>> {
    let tasks = borrowed(goals);
    let periods = (HORIZON / loaded.period).ceil() as usize;
    let mut arrived = vec![false; goals.len()];
    for _ in 0..periods {
        let states = fleet.states();
        for (i, s) in states.iter().enumerate() {
            if let (Some(s), Some((_, g))) = (s, &goals[i]) {
                arrived[i] |= (s[0] - g[0]).hypot(s[1] - g[1]) < loaded.arrive_distance;
            }
        }
        if arrived.iter().all(|a| *a) {
            break;
        }
        let shield = loaded.shield;
        let v = act(
            &tasks,
            &states,
            &mut loaded.policy,
            |q| boltzmann(q, loaded.tau, rng),
            shield.as_ref(),
        )?;
        fleet.send(&v)?;
        fleet.advance(loaded.period);
    }
    let actual = fleet.states();
    Ok(predicted
        .ends
        .iter()
        .zip(&actual)
        .filter_map(|(p, a)| {
            let (p, a) = ((*p)?, (*a)?);
            Some((p[0] - a[0]).hypot(p[1] - a[1]))
        })
        .collect())
}

fn report(
    args: &Args,
    plan_ms: &mut [f64],
    call_ms: &mut [f64],
    errors: &mut [f64],
) -> anyhow::Result<()> {
    for v in [&mut *plan_ms, &mut *call_ms, &mut *errors] {
        v.sort_by(f64::total_cmp);
    }
    let right = errors.iter().filter(|&&e| e <= RIGHT_WITHIN).count();
    let share = right as f64 / errors.len().max(1) as f64;
    let (p50, p90, call) = (quantile(plan_ms, 0.5), quantile(plan_ms, 0.9), quantile(call_ms, 0.5));
    if args.json {
        let j = serde_json::json!({
            "robots": args.robots, "trials": args.trials,
            "plan_p50_ms": p50, "plan_p90_ms": p90, "policy_call_p50_ms": call,
            "plan_over_call": p50 / call,
            "predicted_within_0_2_m": share, "robots_compared": errors.len(),
            "error_p50_m": quantile(errors, 0.5), "error_p90_m": quantile(errors, 0.9),
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    println!(
        "{} robots, {} trials: plan p50 {p50:.1} ms, p90 {p90:.1} ms ({:.0} x one policy call, \
         p50 {call:.2} ms); predicted last position within {RIGHT_WITHIN} m of the actual for \
         {right} / {} robots ({:.0} %), error p50 {:.3} m, p90 {:.3} m",
        args.robots,
        args.trials,
        p50 / call,
        errors.len(),
        share * 100.0,
        quantile(errors, 0.5),
        quantile(errors, 0.9)
    );
    Ok(())
}
