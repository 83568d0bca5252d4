//! What the CLI writes, under every way writing can go wrong: an output file is either complete
//! or absent (never half-written, no temporary file left behind) whether the command ends,
//! fails, runs out of disk, hits a file-size limit or is stopped by a signal; a symlink is
//! followed, a FIFO or device is written into, never replaced; `-` is standard output; every
//! output path is checked before the work starts; standard output that cannot be written is a
//! message and exit 1, never a panic.

#![cfg(unix)]

mod common;

use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{files_in, softstep, stderr};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn no_panic(o: &Output) {
    let err = stderr(o);
    assert!(!err.contains("panicked") && o.status.code() != Some(101), "panic: {err}");
}

#[test]
fn a_symlinked_output_keeps_its_link_and_replaces_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real");
    std::fs::create_dir(&real).unwrap();
    std::fs::write(real.join("final.json"), "old").unwrap();
    let link = dir.path().join("final.json");
    std::os::unix::fs::symlink("real/final.json", &link).unwrap();
    // A dangling link: its target is created.
    let dangling = dir.path().join("t.csv");
    std::os::unix::fs::symlink("real/t.csv", &dangling).unwrap();
    let o =
        softstep(&["run", "box-good", "--duration", "0.1", "--save-final", s(&link), "--out", s(&dangling)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link is still a link");
    assert!(std::fs::symlink_metadata(&dangling).unwrap().file_type().is_symlink());
    assert!(std::fs::read_to_string(real.join("final.json")).unwrap().contains("softstep-scene/1"));
    assert!(std::fs::read_to_string(real.join("t.csv")).unwrap().starts_with("time,"));
    assert_eq!(files_in(&real).len(), 2, "no temporary files: {:?}", files_in(&real));
}

#[test]
fn a_symlink_loop_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    std::os::unix::fs::symlink(&b, &a).unwrap();
    std::os::unix::fs::symlink(&a, &b).unwrap();
    for args in [vec!["run", "box-good", "--save-final", s(&a)], vec!["run", s(&a)]] {
        let o = softstep(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("symlink loop"), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn a_replaced_file_keeps_its_permissions() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("final.json");
    std::fs::write(&out, "old").unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o640)).unwrap();
    let o = softstep(&["run", "box-good", "--duration", "0.1", "--save-final", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(std::fs::metadata(&out).unwrap().permissions().mode() & 0o777, 0o640);
}

#[test]
fn a_fifo_is_written_into_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    let c = std::ffi::CString::new(s(&fifo)).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let o = softstep(&["run", "box-good", "--duration", "0.1", "--save-final", s(&fifo)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Checked before joining: had the FIFO been replaced, its reader would wait forever.
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "the FIFO is still a FIFO");
    assert!(reader.join().unwrap().contains("softstep-scene/1"), "the scene went through the FIFO");
    assert_eq!(files_in(dir.path()), vec![fifo]);
}

#[test]
fn a_character_device_is_written_into_not_replaced() {
    // A private copy of /dev/null (only root may make one; skipped otherwise): never the real
    // one, which a regression would replace with a regular file.
    let dir = tempfile::tempdir().unwrap();
    let null = dir.path().join("null");
    let c = std::ffi::CString::new(s(&null)).unwrap();
    // SAFETY: a valid NUL-terminated path; makedev(1, 3) is /dev/null's device number.
    if unsafe { libc::mknod(c.as_ptr(), libc::S_IFCHR | 0o666, libc::makedev(1, 3)) } != 0 {
        eprintln!("skipped: cannot make a device node here");
        return;
    }
    let o = softstep(&["run", "box-good", "--duration", "0.1", "--out", s(&null), "--save-final", s(&null)]);
    assert_eq!(o.status.code(), Some(2), "one file twice is refused: {}", stderr(&o));
    let o = softstep(&["run", "box-good", "--duration", "0.1", "--out", s(&null)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(&null).unwrap().file_type().is_char_device(), "still a device");
    assert_eq!(files_in(dir.path()), vec![null]);
}

#[test]
fn a_dash_is_standard_output() {
    let o = softstep(&["run", "box-good", "--duration", "0.1", "--save-final", "-"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let scene: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is the scene alone");
    assert_eq!(scene["format"], "softstep-scene/1");
    assert!(stderr(&o).contains("box-good with euler"), "the summary goes to stderr: {}", stderr(&o));
    let o = softstep(&["run", "box-good", "--duration", "0.1", "--out", "-"]);
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("time,x0,"));
    let o = softstep(&["run", "box-good", "--out", "-", "--json"]);
    assert_eq!(o.status.code(), Some(2), "--json and - both want stdout: {}", stderr(&o));
    let o = softstep(&["run", "box-good", "--out", "-", "--save-final", "-"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn a_bad_second_output_path_fails_before_the_first_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let o = softstep(&["run", "box-good", "--out", s(&csv), "--save-final", "/no/such/dir/final.json"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("/no/such/dir/final.json"));
    assert!(files_in(dir.path()).is_empty(), "nothing written: {:?}", files_in(dir.path()));
    // figures: a figure whose file cannot be written fails the command before any is drawn.
    let figs = dir.path().join("figs");
    std::fs::create_dir_all(figs.join("energy.png")).unwrap();
    let o = softstep(&["figures", "--out", s(&figs), "--only", "fig1-decent", "--only", "energy"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("energy.png"), "{}", stderr(&o));
    assert_eq!(files_in(&figs), vec![figs.join("energy.png")], "no figure written");
}

#[test]
fn a_file_size_limit_ends_the_run_with_a_message_and_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_softstep"));
    // 10⁷ steps (seconds of work) that must stop at the first failed write.
    cmd.args(["run", "box-good", "--duration", "1e5", "--max-output", "1T", "--out", s(&csv)]);
    // SAFETY: setrlimit is async-signal-safe; it only lowers this child's file-size limit.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit { rlim_cur: 20_000, rlim_max: 20_000 };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let started = Instant::now();
    let o = cmd.output().unwrap();
    assert!(started.elapsed() < Duration::from_secs(2), "the run stopped at the failed write");
    assert_eq!(
        o.status.code(),
        Some(1),
        "a write error, not a kill by SIGXFSZ: {:?} {}",
        o.status,
        stderr(&o)
    );
    assert!(stderr(&o).contains("t.csv") && stderr(&o).contains("too large"), "{}", stderr(&o));
    assert!(files_in(dir.path()).is_empty(), "no partial file: {:?}", files_in(dir.path()));
}

#[test]
fn a_full_standard_output_is_a_message_and_exit_1_in_every_command() {
    let figs = tempfile::tempdir().unwrap();
    let commands: [&[&str]; 9] = [
        &["scenes"],
        &["scene", "box-good"],
        &["run", "box-good", "--duration", "0.1"],
        &["run", "box-good", "--duration", "0.1", "--json"],
        &["diagnose", "box-good", "--integrator", "rk4", "--dt", "0.01", "--duration", "0.1"],
        &["bench", "--scene", "box-good", "--steps", "5"],
        &["convergence", "pendulum", "--integrator", "rk4", "--duration", "0.1", "--steps", "0.01,0.005"],
        &["stability", "--integrator", "euler"],
        &["figures", "--out", s(figs.path()), "--only", "fig1-decent"],
    ];
    for args in commands {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_softstep")).args(args).stdout(full).output().unwrap();
        no_panic(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("standard output: cannot write: No space left"),
            "{args:?}: {}",
            stderr(&o)
        );
    }
}

#[test]
fn a_closed_standard_output_pipe_is_a_message_and_exit_1() {
    // `softstep scene jello-20 | head -1`: the reader goes away after one line.
    use std::io::{BufRead, BufReader};
    let mut child = Command::new(env!("CARGO_BIN_EXE_softstep"))
        .args(["scene", "jello-20"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap(); // then dropped: closed
    let o = child.wait_with_output().unwrap();
    assert_eq!(first.trim(), "{");
    no_panic(&o);
    assert_eq!(o.status.code(), Some(1), "{:?}: {}", o.status, stderr(&o));
    assert!(stderr(&o).contains("standard output") && stderr(&o).contains("Broken pipe"), "{}", stderr(&o));
}

/// Starts a long run writing two outputs into `dir`, waits for its temporary files, sends it
/// `signal`, and returns how it ended.
fn interrupted_run(dir: &Path, signal: i32) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_softstep"))
        .args(["run", "box-good", "--duration", "1e5", "--every", "100"])
        .args(["--out", s(&dir.join("t.csv")), "--save-final", s(&dir.join("final.json"))])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while files_in(dir).len() < 2 {
        assert!(started.elapsed() < Duration::from_secs(5), "the run never opened its outputs");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(50));
    // SAFETY: kill with a valid pid of our own child and a valid signal.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
    child.wait_with_output().unwrap()
}

#[test]
fn a_signal_mid_run_removes_the_temporary_files_and_exits_128_plus_its_number() {
    for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        let dir = tempfile::tempdir().unwrap();
        let o = interrupted_run(dir.path(), signal);
        assert_eq!(o.status.code(), Some(128 + signal), "signal {signal}: {:?} {}", o.status, stderr(&o));
        assert!(stderr(&o).contains("stopped by SIG"), "{}", stderr(&o));
        assert!(files_in(dir.path()).is_empty(), "signal {signal} left {:?}", files_in(dir.path()));
    }
}
