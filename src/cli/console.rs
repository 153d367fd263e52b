//! `khepera console`: an interactive, protocol-aware console with history.

use std::io::{BufRead, IsTerminal, Read};
use std::path::{Path, PathBuf};

use khepera::client::{Client, ErrorKind, Transport};

use super::common::{explain, Connection};

/// Interactive console: type command lines (`H`, `D,10,10`, `help`), see the replies (with what
/// they mean in mm, mm/s and words, on a `  # ` line after a reply that says more than ok). Lines the
/// codec knows are checked and retried like any client call; other lines are sent verbatim.
/// `:quit` (or Ctrl-D) leaves; on leaving the robot is stopped (`D,0,0`). Without a terminal,
/// lines are read from standard input.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The connection.
    #[command(flatten)]
    pub connection: Connection,
    /// History file [default: ~/.khepera_history].
    #[arg(long)]
    pub history: Option<PathBuf>,
    /// Do not send `D,0,0` when leaving.
    #[arg(long)]
    pub no_stop: bool,
}

/// Largest history file loaded, bytes.
pub const MAX_HISTORY_BYTES: u64 = 1 << 20;
/// Longest input line read from standard input, bytes.
pub const MAX_INPUT_LINE: u64 = 4096;

/// True when `path` is a regular file of at most [`MAX_HISTORY_BYTES`] (the history is optional:
/// anything else is skipped with a warning, never read).
fn history_is_loadable(path: &Path) -> bool {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() && m.len() <= MAX_HISTORY_BYTES => true,
        Ok(_) => {
            log::warn!(
                "history {} skipped: not a regular file of at most {MAX_HISTORY_BYTES} bytes",
                path.display()
            );
            false
        }
        Err(_) => false,
    }
}

/// The next line of `input` (without its terminator), `None` at the end; a line longer than
/// [`MAX_INPUT_LINE`] is an error.
fn next_line(input: &mut impl BufRead) -> anyhow::Result<Option<String>> {
    let mut bytes = Vec::new();
    input
        .take(MAX_INPUT_LINE + 1)
        .read_until(b'\n', &mut bytes)?;
    if bytes.is_empty() {
        return Ok(None);
    }
    if bytes.len() as u64 > MAX_INPUT_LINE {
        anyhow::bail!("an input line is longer than {MAX_INPUT_LINE} bytes");
    }
    Ok(Some(String::from_utf8_lossy(&bytes).trim_end().to_string()))
}

/// What the console does with one input line; `false` = leave.
fn handle<T: Transport>(client: &mut Client<T>, line: &str) -> anyhow::Result<bool> {
    let line = line.trim();
    match line {
        "" => return Ok(true),
        ":quit" | ":q" | ":exit" => return Ok(false),
        ":help" => {
            println!("protocol commands (A..W), tools (help, list, restart, serial N); :quit");
            return Ok(true);
        }
        _ => {}
    }
    match client.request_line(line) {
        Ok(lines) if lines.is_empty() => println!("(no reply)"),
        Ok(lines) => {
            for l in &lines {
                println!("{l}");
            }
            if let [only] = lines.as_slice() {
                if let Some(meaning) = explain(only) {
                    println!("  # {meaning}");
                }
            }
        }
        Err(e) if e.kind() == ErrorKind::Io => return Err(e.into()),
        Err(e) => println!("error: {e}"),
    }
    Ok(true)
}

/// Runs the console until `:quit`, end of input or an I/O error.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut client = args.connection.connect()?;
    let result = if std::io::stdin().is_terminal() {
        interactive(&mut client, &args)
    } else {
        let mut result = Ok(());
        let mut input = std::io::stdin().lock();
        while let Some(line) = next_line(&mut input)? {
            match handle(&mut client, &line) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        result
    };
    if !args.no_stop && result.is_ok() {
        client.stop()?;
    }
    result
}

fn interactive<T: Transport>(client: &mut Client<T>, args: &Args) -> anyhow::Result<()> {
    let history = args.history.clone().or_else(|| {
        std::env::var_os("HOME").map(|home| PathBuf::from(home).join(".khepera_history"))
    });
    let mut editor = rustyline::DefaultEditor::new()?;
    if let Some(path) = history.as_deref().filter(|p| history_is_loadable(p)) {
        let _ = editor.load_history(path);
    }
    println!("khepera console on {} (:help, :quit)", args.connection.port);
    let result = loop {
        match editor.readline("khepera> ") {
            Ok(line) => {
                let _ = editor.add_history_entry(line.as_str());
                match handle(client, &line) {
                    Ok(true) => {}
                    Ok(false) => break Ok(()),
                    Err(e) => break Err(e),
                }
            }
            Err(rustyline::error::ReadlineError::Interrupted)
            | Err(rustyline::error::ReadlineError::Eof) => break Ok(()),
            Err(e) => break Err(e.into()),
        }
    };
    if let Some(path) = &history {
        let _ = editor.save_history(path);
    }
    result
}
