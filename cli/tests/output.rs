//! Where the `ris` command writes: standard output for `-`, devices and
//! FIFOs in place, regular files whole or not at all, and every write error
//! as one line and exit status 1 with no success reported.

#![cfg(target_os = "linux")]

mod binary;

use std::fs::{self, File, OpenOptions};
use std::io::{ErrorKind, Read};
use std::os::unix::fs::{FileTypeExt, MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Linux's `O_NONBLOCK`.
const O_NONBLOCK: i32 = 0o4000;

fn ris() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ris"))
}

use binary::{User, listing, ris as run};

/// A fresh folder for one test.
fn scratch(test: &str) -> PathBuf {
    binary::scratch("output", test)
}

/// The command failed as a write error: status 1, one line on standard
/// error naming `mentions`, no panic, and nothing on standard output (no
/// success reported, no JSON).
fn assert_write_error(out: &Output, mentions: &str, case: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{case}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{case}: {stderr}");
    assert!(stderr.starts_with("error: "), "{case}: {stderr}");
    assert!(stderr.contains(mentions), "{case}: {stderr}");
    assert!(!stderr.contains("panicked"), "{case}: {stderr}");
    assert!(
        out.stdout.is_empty(),
        "{case}: {}",
        String::from_utf8_lossy(&out.stdout)
    );
}

/// The quick runs of every command that writes a file, to `target`.
fn writers(target: &str) -> Vec<Vec<String>> {
    let cases: [&[&str]; 4] = [
        &["figure", "--trials", "100", "--out", target],
        &["render", "--size", "8x8", "--lights", "4", "--out", target],
        &[
            "render", "--size", "8x8", "--lights", "4", "--method", "is", "--json", "--out", target,
        ],
        &["tune", "--budget", "3s", "--plot", target],
    ];
    cases
        .iter()
        .map(|c| c.iter().map(|s| s.to_string()).collect())
        .collect()
}

fn assert_still_dev_full() {
    let meta = fs::metadata("/dev/full").unwrap();
    assert!(meta.file_type().is_char_device(), "/dev/full was replaced");
}

/// `/dev/full` takes every open and fails every write: each command ends
/// with "No space left on device", status 1, and `/dev/full` stays the
/// device (before, the figure said "written" and exited 0, and as root the
/// rename replaced the device with a regular file). A report on standard
/// output that fails is a write error too, and so is the help.
#[test]
fn dev_full_is_a_write_error() {
    for args in writers("/dev/full") {
        let out = ris().args(&args).output().unwrap();
        assert_write_error(&out, "No space left on device", &args.join(" "));
        assert!(String::from_utf8_lossy(&out.stderr).contains("/dev/full"));
        assert_still_dev_full();
    }
    for args in [
        &["book", "--n", "10"][..],
        &["book", "--n", "10", "--json"],
        &["figure", "--trials", "100", "--out", "-"],
        &["--help"],
    ] {
        let out = ris()
            .args(args)
            .stdout(File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        assert_write_error(&out, "No space left on device", &args.join(" "));
        assert!(String::from_utf8_lossy(&out.stderr).contains("writing standard output"));
        assert_still_dev_full();
    }
}

/// Runs `args` with a FIFO at `fifo` and returns what the FIFO carried and
/// the run's output. The test holds the read end open (non-blocking) from
/// before the run, so that neither side waits for the other, and drains it
/// while the command runs.
fn through_fifo(fifo: &Path, args: &[String]) -> (Vec<u8>, Output) {
    let status = Command::new("mkfifo").arg(fifo).status().unwrap();
    assert!(status.success(), "mkfifo");
    let mut reader = OpenOptions::new()
        .read(true)
        .custom_flags(O_NONBLOCK)
        .open(fifo)
        .unwrap();
    let mut child = ris()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let (mut carried, mut buffer) = (Vec::new(), vec![0u8; 1 << 16]);
    loop {
        match reader.read(&mut buffer) {
            Ok(0) => {
                // No writer now: not yet opened, or done and closed.
                if child.try_wait().unwrap().is_some() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            Ok(n) => carried.extend_from_slice(&buffer[..n]),
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(1))
            }
            Err(e) => panic!("reading the FIFO: {e}"),
        }
        assert!(Instant::now() < deadline, "{args:?} did not finish");
    }
    // What the writer left before it exited.
    while let Ok(n @ 1..) = reader.read(&mut buffer) {
        carried.extend_from_slice(&buffer[..n]);
    }
    (carried, child.wait_with_output().unwrap())
}

/// A FIFO is opened and written directly, never replaced: the reader
/// receives the whole SVG or PNG, and the path is still a FIFO after.
#[test]
fn a_fifo_is_written_in_place() {
    let dir = scratch("fifo");
    let cases: [(&str, &[&str], &[u8]); 3] = [
        ("figure", &["figure", "--trials", "100", "--out"], b"<svg"),
        (
            "render",
            &["render", "--size", "8x8", "--lights", "4", "--out"],
            b"\x89PNG\r\n\x1a\n",
        ),
        ("tune", &["tune", "--budget", "3s", "--plot"], b"<svg"),
    ];
    for (name, args, magic) in cases {
        let fifo = dir.join(format!("{name}.fifo"));
        let mut args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        args.push(fifo.to_str().unwrap().into());
        let (carried, out) = through_fifo(&fifo, &args);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let meta = fs::symlink_metadata(&fifo).unwrap();
        assert!(meta.file_type().is_fifo(), "{name}: the FIFO was replaced");
        assert!(
            carried.starts_with(magic),
            "{name}: {} bytes",
            carried.len()
        );
        if magic == b"<svg" {
            let text = String::from_utf8(carried).unwrap();
            assert!(text.trim_end().ends_with("</svg>"), "{name}: cut short");
        }
        let names = listing(&dir);
        assert!(names.iter().all(|n| n.ends_with(".fifo")), "{names:?}");
    }
}

/// `--out -` (and `--plot -`) writes the bytes to standard output and the
/// table to standard error, and creates no file named `-`. With `--json`,
/// which also wants standard output, it is refused as a usage error, as is
/// `--method all`, which writes several images beside `--out`.
#[test]
fn dash_is_standard_output() {
    let dir = scratch("dash");
    let cases: [(&[&str], &[u8], &str); 3] = [
        (
            &["figure", "--trials", "100", "--out", "-"],
            b"<svg",
            "figure written to standard output",
        ),
        (
            &["render", "--size", "8x8", "--lights", "4", "--out", "-"],
            b"\x89PNG\r\n\x1a\n",
            "written to standard output",
        ),
        (
            &["tune", "--budget", "3s", "--plot", "-"],
            b"<svg",
            "efficiency 1/(σ²t)",
        ),
    ];
    for (args, magic, table) in cases {
        let out = ris().args(args).current_dir(&dir).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {stderr}");
        assert!(out.stdout.starts_with(magic), "{args:?}");
        assert!(stderr.contains(table), "{args:?}: {stderr}");
        assert!(listing(&dir).is_empty(), "{args:?}: {:?}", listing(&dir));
    }
    for args in [
        &["figure", "--trials", "100", "--json", "--out", "-"][..],
        &["render", "--size", "8x8", "--json", "--out", "-"],
        &["tune", "--budget", "3s", "--json", "--plot", "-"],
        &["render", "--size", "8x8", "--method", "all", "--out", "-"],
        &[
            "render",
            "--size",
            "8x8",
            "--method",
            "all",
            "--reference",
            "-",
        ],
    ] {
        let out = ris().args(args).current_dir(&dir).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(" -"), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
        assert!(listing(&dir).is_empty(), "{args:?}: {:?}", listing(&dir));
    }
}

/// Paths that cannot be written fail before the long run, with status 1
/// and one line naming the flag, and leave nothing behind: a folder that
/// does not exist, a path under a regular file, a folder as the target, and
/// a read-only folder, which root may write, so that a root test runs
/// that case as an unprivileged user.
#[test]
fn unwritable_paths_fail_cleanly() {
    let dir = scratch("unwritable");
    fs::write(dir.join("file"), b"a regular file").unwrap();
    fs::create_dir(dir.join("folder")).unwrap();
    let before = listing(&dir);
    let targets = [
        dir.join("missing").join("out"),
        dir.join("file").join("out"),
        dir.join("folder"),
    ];
    for target in &targets {
        for args in writers(target.to_str().unwrap()) {
            let out = ris().args(&args).output().unwrap();
            let flag = &args[args.len() - 2];
            assert_write_error(
                &out,
                &format!("{flag} {}", target.display()),
                &args.join(" "),
            );
            assert_eq!(listing(&dir), before, "{args:?}");
            assert!(listing(&dir.join("folder")).is_empty(), "{args:?}");
        }
    }
    // A read-only folder refuses all but root: as root, the run is made as
    // an unprivileged user, so that the case runs wherever the tests do.
    let read_only = dir.join("read-only");
    fs::create_dir(&read_only).unwrap();
    fs::set_permissions(&read_only, fs::Permissions::from_mode(0o555)).unwrap();
    let user = if binary::is_root() {
        User::Nobody
    } else {
        User::Own
    };
    let target = read_only.join("out");
    for args in writers(target.to_str().unwrap()) {
        let out = user.ris().args(&args).output().unwrap();
        assert_write_error(
            &out,
            "Permission denied",
            &format!("{user:?}: {}", args.join(" ")),
        );
        assert!(listing(&read_only).is_empty(), "{args:?}");
    }
    fs::set_permissions(&read_only, fs::Permissions::from_mode(0o755)).unwrap();
}

/// The writers of every kind of file, each over `dir/<stem>…`: the flags of
/// a quick run, and the file it replaces (the figure, an image, an error
/// image of `all`, the convergence plot and the tuner's plot).
fn replacing_writers(dir: &Path) -> Vec<(Vec<String>, PathBuf)> {
    let render = "render --size 8x8 --lights 4 --spp 2";
    let cases = [
        ("figure --trials 100 --out", "f.svg", "f.svg"),
        (&format!("{render} --out"), "r.png", "r.png"),
        (
            &format!("{render} --method all --out"),
            "a.png",
            "a-ris-error.png",
        ),
        (
            &format!("{render} --convergence --out"),
            "c.png",
            "c-convergence.svg",
        ),
        ("tune --budget 3s --plot", "t.svg", "t.svg"),
    ];
    cases
        .into_iter()
        .map(|(flags, target, replaced)| {
            let mut args: Vec<String> = flags.split(' ').map(String::from).collect();
            args.push(dir.join(target).to_str().unwrap().into());
            (args, dir.join(replaced))
        })
        .collect()
}

/// The permission bits of `path`.
fn mode(path: &Path) -> u32 {
    fs::metadata(path).unwrap().permissions().mode() & 0o7777
}

/// Writing over an existing regular file keeps its permission bits (a
/// private 600 file stays 600, not 644) and its owner, for every writer,
/// run as the tests' own user and, when that is root, as an unprivileged
/// user too; root keeps the owner of a file it replaces.
#[test]
fn writes_keep_the_mode_they_replace() {
    for user in User::all() {
        let dir = binary::shared_scratch("output", &format!("keep-{user:?}"));
        for wanted in [0o600, 0o640] {
            for (args, file) in replacing_writers(&dir) {
                fs::write(&file, b"old").unwrap();
                fs::set_permissions(&file, fs::Permissions::from_mode(wanted)).unwrap();
                // As root, a file of another user's: its owner must stay.
                let owner = if binary::is_root() {
                    binary::NOBODY
                } else {
                    fs::metadata(&file).unwrap().uid()
                };
                if binary::is_root() {
                    User::Nobody.own(&file);
                }
                let out = user.ris().args(&args).output().unwrap();
                let case = format!("{user:?} {wanted:o} {}", args.join(" "));
                assert!(
                    out.status.success(),
                    "{case}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                assert_ne!(fs::read(&file).unwrap(), b"old", "{case}: not replaced");
                assert_eq!(mode(&file), wanted, "{case}");
                assert_eq!(fs::metadata(&file).unwrap().uid(), owner, "{case}");
            }
            assert!(
                listing(&dir).iter().all(|n| !n.ends_with(".partial")),
                "{:?}",
                listing(&dir)
            );
        }
    }
}

/// A regular file the writer may not write is refused before the run,
/// status 1, one line naming it, left as it was (contents and mode) with
/// no temporary file beside it: one with no write bit in its mode (444),
/// for every user, root too; and one the operating system refuses (as an
/// unprivileged user: root's 644 file, or one's own 466 file, which all
/// but its owner may write, tried when the tests do not run as root).
#[test]
fn unwritable_files_are_refused() {
    for user in User::all() {
        let dir = binary::shared_scratch("output", &format!("refuse-{user:?}"));
        let mut cases = vec![(0o444, true, "a read-only file (mode 444)")];
        match user {
            User::Nobody => cases.push((0o644, false, "Permission denied")),
            User::Own if !binary::is_root() => cases.push((0o466, true, "Permission denied")),
            User::Own => {}
        }
        for (wanted, owned, reason) in cases {
            for (args, file) in replacing_writers(&dir) {
                fs::write(&file, b"old").unwrap();
                if owned {
                    user.own(&file);
                }
                fs::set_permissions(&file, fs::Permissions::from_mode(wanted)).unwrap();
                let before = listing(&dir);
                let out = user.ris().args(&args).output().unwrap();
                let case = format!("{user:?} {wanted:o} {}", args.join(" "));
                assert_write_error(&out, reason, &case);
                assert!(
                    String::from_utf8_lossy(&out.stderr).contains(file.to_str().unwrap()),
                    "{case}"
                );
                assert_eq!(fs::read(&file).unwrap(), b"old", "{case}");
                assert_eq!(mode(&file), wanted, "{case}");
                assert_eq!(listing(&dir), before, "{case}");
                fs::set_permissions(&file, fs::Permissions::from_mode(0o644)).unwrap();
                fs::remove_file(&file).unwrap();
            }
        }
    }
}

/// A write that fails part-way (here the file-size limit, with its signal
/// ignored, so the write returns "File too large") leaves the old file
/// whole and no temporary file beside it, and reports no success.
#[test]
fn a_failed_write_leaves_no_partial_file() {
    let dir = scratch("partial");
    let cases: [(&str, &[&str]); 2] = [
        ("figure.svg", &["figure", "--trials", "100", "--out"]),
        (
            "out.png",
            // 64×64: a PNG of some kilobytes, over the limit.
            &["render", "--size", "64x64", "--lights", "4", "--out"],
        ),
    ];
    for (name, args) in cases {
        let target = dir.join(name);
        fs::write(&target, b"the previous contents").unwrap();
        // sh: ignore SIGXFSZ (exec keeps an ignored signal ignored), limit
        // files to 2 blocks (1 KiB or 2 KiB), then run ris.
        let out = Command::new("sh")
            .arg("-c")
            .arg("trap '' XFSZ; ulimit -f 2; exec \"$@\"")
            .arg("sh")
            .arg(env!("CARGO_BIN_EXE_ris"))
            .args(args)
            .arg(&target)
            .output()
            .unwrap();
        assert_write_error(&out, "File too large", name);
        assert_eq!(fs::read(&target).unwrap(), b"the previous contents");
        assert_eq!(listing(&dir), [name], "{name}: a temporary file is left");
        fs::remove_file(&target).unwrap();
    }
}

/// Without a failure the file is written whole and replaces what was there.
#[test]
fn a_regular_file_is_replaced_whole() {
    let dir = scratch("regular");
    let target = dir.join("figure.svg");
    fs::write(&target, b"old").unwrap();
    let out = run(&[
        "figure",
        "--trials",
        "100",
        "--out",
        target.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let svg = fs::read_to_string(&target).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(listing(&dir), ["figure.svg"]);
}
