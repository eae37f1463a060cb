//! Progress bars: drawn on a terminal during the long runs (`book`,
//! `figure`, `render`'s reference and renders, `tune`), silent when
//! standard error is not a terminal and under `--json`.

#![cfg(target_os = "linux")]

use std::io::Write;
use std::process::{Command, Output};

/// Runs that last long enough (a second or so) for the bar to be drawn,
/// each with a phrase of its bar.
const RUNS: [(&[&str], &str); 5] = [
    (
        &["book", "--m", "1000", "--n", "20000"],
        "% of the candidates",
    ),
    (
        &["figure", "--trials", "200000", "--out"],
        "chunks of candidate sets",
    ),
    (
        &["render", "--size", "128x128", "--spp", "64", "--out"],
        " rows, ",
    ),
    (
        &[
            "render", "--method", "all", "--size", "64x48", "--spp", "32", "--out",
        ],
        "the reference",
    ),
    (&["tune", "--budget", "3s"], "grid points"),
];

/// The arguments of run `args`, with a fresh file for a trailing `--out`.
fn with_out(args: &[&str], test: &str, i: usize) -> Vec<String> {
    let mut args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    if args.last().is_some_and(|a| a == "--out") {
        let dir = std::env::temp_dir().join(format!("ris-progress-{test}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let name = if args[0] == "figure" {
            "f.svg"
        } else {
            "r.png"
        };
        args.push(dir.join(format!("{i}-{name}")).to_str().unwrap().into());
    }
    args
}

/// Runs `ris args` on a pseudo-terminal (util-linux `script`), returning
/// everything the terminal received, standard output and standard error
/// alike, and the exit status; `None`, said on standard error, where
/// `script` is not installed.
fn on_a_terminal(args: &[String]) -> Option<Output> {
    let mut line = shell_quote(env!("CARGO_BIN_EXE_ris"));
    for a in args {
        line.push(' ');
        line.push_str(&shell_quote(a));
    }
    match Command::new("script")
        .args(["--quiet", "--return", "--command", &line, "/dev/null"])
        .env("TERM", "xterm")
        .output()
    {
        Ok(out) => Some(out),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // Past the harness's capture, so that the skip shows.
            let _ = writeln!(
                std::io::stderr(),
                "skipped a terminal test: util-linux `script`, which makes the terminal, is not installed"
            );
            None
        }
        Err(e) => panic!("script: {e}"),
    }
}

fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// On a terminal each long run draws its bar.
#[test]
fn long_runs_show_progress_on_a_terminal() {
    for (i, (args, phrase)) in RUNS.iter().enumerate() {
        let args = with_out(args, "terminal", i);
        let Some(out) = on_a_terminal(&args) else {
            return;
        };
        let seen = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{args:?}: {seen}");
        assert!(
            seen.contains(phrase),
            "{args:?}: no bar with {phrase:?} in {seen:?}"
        );
    }
}

/// Under `--json`, even on a terminal, the terminal receives the JSON
/// object alone: one line, no bar.
#[test]
fn json_runs_are_silent_on_a_terminal() {
    for (i, (args, phrase)) in RUNS.iter().enumerate() {
        let mut args = with_out(args, "json", i);
        args.push("--json".into());
        let Some(out) = on_a_terminal(&args) else {
            return;
        };
        let seen = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{args:?}: {seen}");
        assert!(!seen.contains(phrase), "{args:?}: a bar in {seen:?}");
        let lines: Vec<&str> = seen.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "{args:?}: {seen:?}");
        assert!(lines[0].starts_with('{') && lines[0].trim_end().ends_with('}'));
    }
}

/// Off a terminal (standard error a pipe, as here), nothing but the table
/// is printed: standard error stays empty.
#[test]
fn no_progress_off_a_terminal() {
    for (i, (args, _)) in RUNS.iter().enumerate() {
        let args = with_out(args, "pipe", i);
        let out = Command::new(env!("CARGO_BIN_EXE_ris"))
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?}: {stderr:?}");
        assert!(!out.stdout.is_empty(), "{args:?}: no table");
    }
}
