//! `sim`: drive, round-trip, benchmark and render the simulator's tasks.

use anyhow::{Context, Result};
use av_cli::stats::median;
use clap::{Parser, Subcommand};
use kernels::CountingAlloc;
use serde_json::json;
use sim::eval::{AgentKind, drive, roundtrip};
use sim::{Action, BEV_LEN, Env, EnvConfig, POLICY_OBS_LEN, RuleBasedAgent, Task};
use std::path::PathBuf;
use std::time::Instant;

/// Counts allocations so that `sim bench` can report allocations per step.
#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// The driving simulator of the reset-free training system.
#[derive(Parser, Debug)]
#[command(name = "sim", version, about)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// The task, episode count, seed and output form of `drive` and `roundtrip`.
#[derive(clap::Args, Debug)]
struct Episodes {
    #[arg(long)]
    task: Task,
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..))]
    episodes: u64,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Drive N episodes of a task with a fixed agent and report outcomes.
    Drive {
        #[arg(long, default_value = "rule-based")]
        agent: AgentKind,
        #[command(flatten)]
        run: Episodes,
    },
    /// The rule-based agent drives initial state → goal → a drawn initial state, N times.
    Roundtrip {
        #[command(flatten)]
        run: Episodes,
    },
    /// Single-thread simulation speed, with and without the BEV mask: medians over repeats.
    Bench {
        #[arg(long, default_value = "four-way")]
        task: Task,
        #[arg(long, default_value_t = 200_000, value_parser = clap::value_parser!(u64).range(1..))]
        steps: u64,
        /// Timed runs of each measurement (the median is reported).
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..))]
        repeat: u64,
        #[arg(long)]
        json: bool,
    },
    /// Draw the map, routes, initial states, goal and vehicles, with the BEV beside it.
    Render {
        #[arg(long)]
        task: Task,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Initial state to show.
        #[arg(long, default_value_t = 0)]
        initial_state: usize,
        /// Steps to simulate (rule-based agent) before drawing.
        #[arg(long, default_value_t = 60)]
        steps: u32,
        #[arg(long)]
        out: PathBuf,
    },
}

fn main() -> std::process::ExitCode {
    GLOBAL.enable();
    av_cli::main("sim", |cli: Cli| {
        run(cli)?;
        Ok(std::process::ExitCode::SUCCESS)
    })
}

fn run(cli: Cli) -> Result<()> {
    match cli.cmd {
        Cmd::Drive { agent, run } => {
            let t0 = Instant::now();
            let r = drive(
                run.task,
                agent,
                run.episodes as usize,
                run.seed,
                EnvConfig::default(),
            )?;
            let secs = t0.elapsed().as_secs_f64();
            let n = r.episodes as f64;
            let out = json!({
                "task": r.task, "agent": r.agent, "episodes": r.episodes, "step_limit": r.step_limit,
                "success_rate": r.successes as f64 / n, "collision_rate": r.collisions as f64 / n,
                "timeout_rate": r.timeouts as f64 / n, "avg_steps": r.steps as f64 / n,
                "steps_per_sec": r.steps as f64 / secs,
                "digest": format!("{:016x}", r.digest),
            });
            print_report(&out, run.json);
        }
        Cmd::Roundtrip { run } => {
            let r = roundtrip(
                run.task,
                run.episodes as usize,
                run.seed,
                EnvConfig::default(),
            )?;
            let out = json!({
                "task": r.task, "trips": r.trips,
                "return_success_rate": r.returned as f64 / r.trips as f64,
                "goal_success_rate": r.reached_goal as f64 / r.trips as f64,
                "collisions": r.collisions, "avg_steps": r.steps as f64 / r.trips as f64,
            });
            print_report(&out, run.json);
        }
        Cmd::Bench {
            task,
            steps,
            repeat,
            json,
        } => {
            let (mut plain, mut with_bev, mut rule) = (Vec::new(), Vec::new(), Vec::new());
            let mut allocs: f64 = 0.0;
            for _ in 0..repeat {
                plain.push(bench(task, steps, false)?.0);
                let (rate, a) = bench(task, steps, true)?;
                with_bev.push(rate);
                allocs = allocs.max(a);
                rule.push(bench_rule_based(task, steps / 4)?);
            }
            let out = json!({
                "task": task.name(), "steps": steps, "repeat": repeat,
                "steps_per_sec_median": median(&mut plain),
                "steps_per_sec_bev_median": median(&mut with_bev),
                "rule_based_steps_per_sec_median": median(&mut rule),
                "allocs_per_step_max": allocs,
            });
            print_report(&out, json);
        }
        Cmd::Render {
            task,
            seed,
            initial_state,
            steps,
            out,
        } => {
            let mut env = Env::new(task, EnvConfig::default());
            env.reset(initial_state, seed).map_err(av_cli::bad_input)?;
            let mut agent = RuleBasedAgent::new(&env);
            for _ in 0..steps {
                let a = agent.act(&env);
                if env.step(a).done {
                    break;
                }
            }
            let img = sim::render::render(&env, 720, 4);
            write_png(&out, &img).with_context(|| format!("cannot write {}", out.display()))?;
            println!("wrote {} ({}x{})", out.display(), img.width, img.height);
        }
    }
    Ok(())
}

fn print_report(v: &serde_json::Value, json: bool) {
    if json {
        println!("{v}");
    } else if let Some(obj) = v.as_object() {
        let parts: Vec<String> = obj.iter().map(|(k, v)| format!("{k}={v}")).collect();
        println!("{}", parts.join("  "));
    }
}

/// Steps per second of `step` + policy observation (+ BEV), cycling actions, resetting at
/// episode ends; allocations counted after a warm-up.
fn bench(task: Task, steps: u64, with_bev: bool) -> Result<(f64, f64)> {
    let mut env = Env::new(task, EnvConfig::default());
    let n_init = env.num_initial_states();
    let mut obs = vec![0.0f32; POLICY_OBS_LEN];
    let mut bev = vec![0u8; BEV_LEN];
    let mut episode = 0u64;
    env.reset(0, 0)?;
    let pattern = [
        Action::Go,
        Action::Go,
        Action::Crawl,
        Action::Go,
        Action::Stop,
        Action::Go,
        Action::Go,
    ];
    let mut run = |n: u64, env: &mut Env| -> Result<()> {
        for k in 0..n {
            let r = env.step(pattern[(k % pattern.len() as u64) as usize]);
            env.write_policy_obs(&mut obs)?;
            if with_bev {
                env.write_bev(&mut bev)?;
            }
            if r.done || r.truncated {
                episode += 1;
                env.reset((episode % n_init as u64) as usize, episode)?;
            }
        }
        Ok(())
    };
    run(steps / 10 + 1, &mut env)?;
    let a0 = CountingAlloc::total().unwrap_or(0);
    let t0 = Instant::now();
    run(steps, &mut env)?;
    let secs = t0.elapsed().as_secs_f64();
    let allocs = CountingAlloc::total().unwrap_or(0) - a0;
    Ok((steps as f64 / secs, allocs as f64 / steps as f64))
}

fn bench_rule_based(task: Task, steps: u64) -> Result<f64> {
    let mut env = Env::new(task, EnvConfig::default());
    let n_init = env.num_initial_states();
    let mut episode = 0u64;
    env.reset(0, 0)?;
    let mut agent = RuleBasedAgent::new(&env);
    let t0 = Instant::now();
    for _ in 0..steps {
        let a = agent.act(&env);
        let r = env.step(a);
        if r.done || r.truncated {
            episode += 1;
            env.reset((episode % n_init as u64) as usize, episode)?;
        }
    }
    Ok(steps as f64 / t0.elapsed().as_secs_f64())
}

fn write_png(path: &PathBuf, img: &sim::render::Image) -> Result<()> {
    let file = std::fs::File::create(path)?;
    let mut enc = png::Encoder::new(
        std::io::BufWriter::new(file),
        img.width as u32,
        img.height as u32,
    );
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header()?;
    w.write_image_data(&img.rgb)?;
    Ok(())
}
