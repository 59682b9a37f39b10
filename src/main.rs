//! The `grasp-synth` command: `serve` runs the HTTP service, `migrate` prepares the database,
//! `openapi` prints the API description, `demo` stores a demo hand, `eval` reproduces the
//! paper's experiments.

use clap::{Parser, Subcommand, ValueEnum};
use grasp_synth::api::Application;
use grasp_synth::config::Settings;

#[derive(Parser)]
#[command(
    name = "grasp-synth",
    version,
    about = "Learning-based grasp synthesis service"
)]
struct Cli {
    /// Log format.
    #[arg(long, env = "GRASP_SYNTH_LOG_FORMAT", value_enum, default_value_t = LogFormat::Pretty, global = true)]
    log_format: LogFormat,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum LogFormat {
    Pretty,
    Json,
}

#[derive(Subcommand)]
enum Command {
    /// Serve the HTTP API.
    Serve(Settings),
    /// Apply the database migrations and exit.
    Migrate {
        /// SQLite database file, created if missing.
        #[arg(long, env = "GRASP_SYNTH_DATABASE", default_value = "./grasp-synth.db")]
        database: std::path::PathBuf,
    },
    /// Print the OpenAPI 3.1 document (what `GET /openapi.json` serves) and exit.
    Openapi,
    /// Store a demo hand (`demo-jaw`), simulated operator examples and a trained model.
    Demo {
        /// SQLite database file, created if missing.
        #[arg(long, env = "GRASP_SYNTH_DATABASE", default_value = "./grasp-synth.db")]
        database: std::path::PathBuf,
    },
    /// Reproduce the paper's experiments and write a report (Markdown, JSON, SVG).
    Eval {
        /// Directory of the report, created if missing.
        #[arg(long, default_value = "eval-report")]
        out: std::path::PathBuf,
        /// A reduced protocol (well under a minute).
        #[arg(long)]
        quick: bool,
        /// Seed of every draw.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Run only the real-mesh part: leave one real object out, judged on its mesh
        /// (writes `real-meshes.md` and `real-meshes.json`).
        #[arg(long)]
        real: bool,
        /// The real objects' meshes (`*.obj`).
        #[arg(long, default_value_os_t = grasp_synth::sim::mesh::objects_dir())]
        objects_dir: std::path::PathBuf,
        /// With `--real`: leave out only these objects (comma-separated names).
        #[arg(long, value_delimiter = ',')]
        only: Option<Vec<String>>,
        /// With `--real`: train and plan without sheets looked for (both faces of thin walls
        /// kept apart on clouds without a viewpoint, as `POST …/train` does for 3D hands
        /// unless `features.sheets` is false).
        #[arg(long)]
        no_sheets: bool,
    },
}

/// Runs `work` with a progress bar on stderr that shows each named stage's count.
fn with_progress<T>(work: impl FnOnce(&mut dyn FnMut(&str, usize, usize)) -> T) -> T {
    let bar = progress_bar();
    let mut stage = String::new();
    let mut progress = |name: &str, done: usize, total: usize| {
        if stage != name {
            stage = name.to_string();
            bar.set_message(stage.clone());
            bar.set_length(total as u64);
        }
        bar.set_position(done as u64);
    };
    let out = work(&mut progress);
    bar.finish_and_clear();
    out
}

/// A progress bar on stderr.
fn progress_bar() -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:40} [{bar:30}] {pos}/{len} {elapsed_precise}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}

/// Runs the real-mesh part of `eval` and writes its report.
fn eval_real(
    out: &std::path::Path,
    seed: u64,
    objects_dir: &std::path::Path,
    only: Option<Vec<String>>,
    sheets: bool,
) -> anyhow::Result<()> {
    use grasp_synth::eval::real::{RealSettings, leave_one_real_object_out, real_markdown};
    let objects = grasp_synth::sim::mesh::load_objects(objects_dir)?;
    let settings = RealSettings {
        objects: only,
        sheets,
        ..RealSettings::full(seed)
    };
    let report = with_progress(|p| leave_one_real_object_out(&objects, &settings, p))?;
    std::fs::create_dir_all(out)?;
    let text = real_markdown(&report);
    std::fs::write(out.join("real-meshes.md"), &text)?;
    std::fs::write(
        out.join("real-meshes.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    eprint!("{text}");
    Ok(())
}

/// Runs `eval` with a progress bar on stderr and writes the report.
fn eval(out: &std::path::Path, quick: bool, seed: u64) -> anyhow::Result<()> {
    use grasp_synth::eval::{EvalSettings, run, write_report};
    let settings = if quick {
        EvalSettings::quick(seed)
    } else {
        EvalSettings::full(seed)
    };
    let report = with_progress(|p| run(&settings, p))?;
    let written = write_report(&report, out)?;
    for check in &report.checks {
        eprintln!(
            "{} {}: {} (target {})",
            if check.met { "ok  " } else { "MISS" },
            check.name,
            check.value,
            check.target
        );
    }
    eprintln!(
        "report in {} ({} files, {:.0} s)",
        out.display(),
        written.len(),
        report.seconds
    );
    Ok(())
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Command::Openapi = cli.command {
        print!("{}", grasp_synth::api::openapi_json());
        return Ok(());
    }
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,tower_http=info"));
    let builder = tracing_subscriber::fmt().with_env_filter(filter);
    match cli.log_format {
        LogFormat::Json => builder.json().init(),
        LogFormat::Pretty => builder.init(),
    }
    match cli.command {
        Command::Serve(settings) => {
            let app = Application::build(settings.clone()).await?;
            tracing::info!(bind = %settings.bind, port = app.port(), database = %settings.database.display(), "serving");
            app.run_until_stopped().await?;
        }
        Command::Migrate { database } => {
            let pool = grasp_synth::storage::connect(&database).await?;
            grasp_synth::storage::migrate(&pool).await?;
            tracing::info!(database = %database.display(), "migrations applied");
        }
        Command::Openapi => {}
        Command::Demo { database } => {
            let pool = grasp_synth::storage::connect(&database).await?;
            grasp_synth::storage::migrate(&pool).await?;
            match grasp_synth::api::demo::seed(&pool, 2026).await? {
                Some(d) => println!(
                    "stored hand '{}' with {} examples and model version {} in {}",
                    d.hand,
                    d.examples,
                    d.model_version,
                    database.display()
                ),
                None => println!(
                    "hand '{}' exists in {}; left as it is",
                    grasp_synth::api::demo::DEMO_HAND,
                    database.display()
                ),
            }
        }
        Command::Eval {
            out,
            quick,
            seed,
            real,
            objects_dir,
            only,
            no_sheets,
        } => {
            if real {
                eval_real(&out, seed, &objects_dir, only, !no_sheets)?;
            } else {
                eval(&out, quick, seed)?;
            }
        }
    }
    Ok(())
}
