//! Running the `ris` binary from the command-line tests: one run (also
//! under a time limit, or as an unprivileged user), one JSON report, a
//! scratch folder and its listing.

#![allow(dead_code)]

use std::fs;
use std::io::Read;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The binary run with `args`, to its end.
pub fn ris(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ris"))
        .args(args)
        .output()
        .expect("the ris binary runs")
}

/// The one JSON object a successful run with `args` prints.
pub fn json(args: &[&str]) -> serde_json::Value {
    let out = ris(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "exactly one JSON object");
    serde_json::from_str(&text).expect("valid JSON")
}

/// A fresh, empty folder for test `test` of the group `group`.
pub fn scratch(group: &str, test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ris-{group}-{test}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// The names in a folder, sorted.
pub fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The binary run with `args`, which must end within `limit`: the run is
/// killed and the test fails past it. Standard output and error are read
/// as the run goes, so that a full pipe never stalls it.
pub fn ris_within(args: &[&str], limit: Duration) -> Output {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_ris"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the ris binary runs");
    let drain = |mut pipe: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            pipe.read_to_end(&mut bytes).map(|_| bytes)
        })
    };
    let stdout = drain(Box::new(child.stdout.take().unwrap()));
    let stderr = drain(Box::new(child.stderr.take().unwrap()));
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?} did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Output {
        status,
        stdout: stdout.join().unwrap().unwrap(),
        stderr: stderr.join().unwrap().unwrap(),
    }
}

/// Whether the tests run as root: the owner of a file they make.
pub fn is_root() -> bool {
    let probe = std::env::temp_dir().join(format!("ris-root-probe-{}", std::process::id()));
    fs::write(&probe, b"").unwrap();
    let uid = fs::metadata(&probe).unwrap().uid();
    fs::remove_file(&probe).unwrap();
    uid == 0
}

/// The unprivileged user and group that a root test runs the binary as:
/// `nobody`, `nogroup`.
pub const NOBODY: u32 = 65534;

/// Who runs the binary in a test of permissions: the test's own user, and,
/// when that is root (as in CI), also an unprivileged one, so that the
/// operating system's refusals are tried wherever the tests run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum User {
    /// The user the tests run as.
    Own,
    /// `nobody`, by `setpriv`: only when the tests run as root.
    Nobody,
}

impl User {
    /// The users to try: the own one, and `nobody` under root.
    pub fn all() -> Vec<User> {
        if is_root() {
            vec![User::Own, User::Nobody]
        } else {
            vec![User::Own]
        }
    }

    /// A command that runs the binary as this user: for `nobody`, a copy
    /// in a folder of the temporary directory that every user may read,
    /// since the build's own folder may lie where `nobody` cannot reach.
    pub fn ris(self) -> Command {
        match self {
            User::Own => Command::new(env!("CARGO_BIN_EXE_ris")),
            User::Nobody => {
                let binary = shared_binary();
                let mut command = Command::new("setpriv");
                command
                    .arg(format!("--reuid={NOBODY}"))
                    .arg(format!("--regid={NOBODY}"))
                    .arg("--clear-groups")
                    .arg(binary);
                command
            }
        }
    }

    /// Makes `path` this user's, so that it may write there: for `nobody`,
    /// its owner and group become nobody's.
    pub fn own(self, path: &Path) {
        if self == User::Nobody {
            std::os::unix::fs::chown(path, Some(NOBODY), Some(NOBODY)).unwrap();
        }
    }
}

/// The copy of the binary that `nobody` runs, made once per test process
/// (a hard link where it can be).
fn shared_binary() -> &'static Path {
    static COPY: OnceLock<PathBuf> = OnceLock::new();
    COPY.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("ris-shared-binary-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        fs::set_permissions(&dir, fs::Permissions::from_mode(0o755)).unwrap();
        let copy = dir.join("ris");
        let _ = fs::remove_file(&copy);
        // A hard link costs nothing on the same file system; else a copy.
        if fs::hard_link(env!("CARGO_BIN_EXE_ris"), &copy).is_err() {
            fs::copy(env!("CARGO_BIN_EXE_ris"), &copy).unwrap();
        }
        fs::set_permissions(&copy, fs::Permissions::from_mode(0o755)).unwrap();
        copy
    })
}

/// A fresh folder that every user may write in (mode 777), for tests that
/// run the binary as another user.
pub fn shared_scratch(group: &str, test: &str) -> PathBuf {
    let dir = scratch(group, test);
    fs::set_permissions(&dir, fs::Permissions::from_mode(0o777)).unwrap();
    dir
}
