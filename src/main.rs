//! The `grasp-synth` command: `serve` runs the HTTP service, `migrate` prepares the database,
//! `openapi` prints the API description.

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
    }
    Ok(())
}
