//! `softstep serve` over real sockets on the loopback interface: the page's files with their
//! types and safety headers, nothing outside the served folder (symlinks included), request heads
//! bounded in size and time, and slow or idle clients that cannot starve the others. Every loop
//! here is bounded in count and time, and every socket goes to 127.0.0.1.

use std::io::{BufRead, BufReader, ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A `softstep serve --port 0` on a folder; killed when dropped.
struct Server {
    child: Child,
    addr: SocketAddr,
}

impl Server {
    fn start(dir: &Path) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_softstep"))
            .args(["serve", "--port", "0", "--dir"])
            .arg(dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("softstep serve starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        let url = line.split_whitespace().find(|w| w.starts_with("http://")).unwrap_or_else(|| {
            let _ = child.kill();
            panic!("no address in `{line}`")
        });
        let addr = url.trim_start_matches("http://").trim_end_matches('/').parse().unwrap();
        Server { child, addr }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A folder laid out like web/dist, with a file beside it that must never be served.
fn page() -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    let dist = tmp.path().join("dist");
    std::fs::create_dir_all(dist.join("assets")).unwrap();
    std::fs::write(dist.join("index.html"), "<!doctype html><p>sandbox</p>").unwrap();
    std::fs::write(dist.join("assets/engine.wasm"), b"\0asm\x01\0\0\0").unwrap();
    std::fs::write(dist.join("assets/app.js"), "console.log(1)").unwrap();
    std::fs::write(tmp.path().join("secret.txt"), "private").unwrap();
    tmp
}

/// One response: status code, headers (lower-case names), body.
struct Reply {
    status: u16,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Reply {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers.iter().find(|(k, _)| k == name).map(|(_, v)| v.as_str())
    }
}

/// Sends `head` (a request line and headers, without the blank line; `Connection: close` is
/// added) and reads the whole response.
fn request(addr: SocketAddr, head: &str) -> std::io::Result<Reply> {
    let mut s = TcpStream::connect_timeout(&addr, Duration::from_secs(2))?;
    s.set_read_timeout(Some(Duration::from_secs(5)))?;
    s.write_all(format!("{head}\r\nConnection: close\r\n\r\n").as_bytes())?;
    let mut raw = Vec::new();
    s.read_to_end(&mut raw)?;
    let split = raw.windows(4).position(|w| w == b"\r\n\r\n").ok_or(ErrorKind::InvalidData)?;
    let text = String::from_utf8_lossy(&raw[..split]).into_owned();
    let mut lines = text.split("\r\n");
    let status = lines.next().and_then(|l| l.split(' ').nth(1)).and_then(|c| c.parse().ok()).unwrap_or(0);
    let headers = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_ascii_lowercase(), v.trim().to_string()))
        .collect();
    Ok(Reply { status, headers, body: raw[split + 4..].to_vec() })
}

fn get(addr: SocketAddr, path: &str) -> Reply {
    request(addr, &format!("GET {path} HTTP/1.1\r\nHost: localhost")).expect("a response")
}

#[test]
fn serves_the_page_with_its_types_and_safety_headers() {
    let tmp = page();
    let server = Server::start(&tmp.path().join("dist"));
    let index = get(server.addr, "/?preset=box-good");
    assert_eq!(index.status, 200);
    assert_eq!(index.header("content-type"), Some("text/html; charset=utf-8"));
    assert_eq!(index.body, b"<!doctype html><p>sandbox</p>");
    let wasm = get(server.addr, "/assets/engine.wasm");
    assert_eq!((wasm.status, wasm.header("content-type")), (200, Some("application/wasm")));
    assert_eq!(wasm.body, b"\0asm\x01\0\0\0");
    assert_eq!(
        get(server.addr, "/assets/app.js").header("content-type"),
        Some("text/javascript; charset=utf-8")
    );
    for reply in [&index, &wasm] {
        assert_eq!(reply.header("x-content-type-options"), Some("nosniff"));
        assert_eq!(reply.header("cross-origin-opener-policy"), Some("same-origin"));
        assert_eq!(reply.header("cross-origin-embedder-policy"), Some("require-corp"));
    }
    let head = request(server.addr, "HEAD /assets/engine.wasm HTTP/1.1\r\nHost: localhost").unwrap();
    assert_eq!((head.status, head.header("content-length"), head.body.len()), (200, Some("8"), 0));
    let missing = get(server.addr, "/nothing.js");
    assert_eq!((missing.status, missing.header("x-content-type-options")), (404, Some("nosniff")));
    for method in ["POST", "PUT", "DELETE", "OPTIONS"] {
        let r = request(server.addr, &format!("{method} / HTTP/1.1\r\nHost: localhost\r\nContent-Length: 0"))
            .unwrap();
        assert_eq!(r.status, 405, "{method}");
        assert_eq!(r.header("allow"), Some("GET, HEAD"), "{method}");
        assert_eq!(r.header("x-content-type-options"), Some("nosniff"), "{method}");
    }
}

#[test]
fn nothing_outside_the_folder_is_served_even_through_symlinks() {
    let tmp = page();
    let dist = tmp.path().join("dist");
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(tmp.path().join("secret.txt"), dist.join("leak.txt")).unwrap();
        std::os::unix::fs::symlink(tmp.path(), dist.join("up")).unwrap();
        std::os::unix::fs::symlink(dist.join("assets/app.js"), dist.join("alias.js")).unwrap();
    }
    let server = Server::start(&dist);
    for path in [
        "/../secret.txt",
        "/%2e%2e/secret.txt",
        "/assets/..%2f..%2fsecret.txt",
        "/leak.txt",
        "/up/secret.txt",
    ] {
        let r = get(server.addr, path);
        assert!(matches!(r.status, 400 | 403 | 404), "{path}: {}", r.status);
        assert!(!String::from_utf8_lossy(&r.body).contains("private"), "{path} leaked the file");
    }
    #[cfg(unix)]
    {
        assert_eq!(get(server.addr, "/leak.txt").status, 403);
        assert_eq!(get(server.addr, "/up/secret.txt").status, 403);
        let alias = get(server.addr, "/alias.js");
        assert_eq!(
            (alias.status, alias.body.as_slice()),
            (200, b"console.log(1)".as_slice()),
            "a symlink inside is served"
        );
    }
}

#[test]
fn oversized_request_heads_are_refused() {
    let tmp = page();
    let server = Server::start(&tmp.path().join("dist"));
    let long_target = format!("/?q={}", "a".repeat(9 * 1024));
    assert_eq!(get(server.addr, &long_target).status, 414);
    let big_header = format!("GET / HTTP/1.1\r\nHost: localhost\r\nX-Padding: {}", "b".repeat(20 * 1024));
    assert_eq!(request(server.addr, &big_header).unwrap().status, 431);
    let many: String = (0..100).map(|k| format!("\r\nX-{k}: 1")).collect();
    assert_eq!(
        request(server.addr, &format!("GET / HTTP/1.1\r\nHost: localhost{many}")).unwrap().status,
        431
    );
    assert_eq!(get(server.addr, "/").status, 200, "still serving");
}

/// Reads until the server closes the socket (end of file or reset); false if it is still open
/// at `deadline`.
fn closed_by(mut s: &TcpStream, deadline: Instant) -> bool {
    let mut buf = [0u8; 1024];
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return false;
        }
        s.set_read_timeout(Some(left)).unwrap();
        match s.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => {}
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => return false,
            Err(_) => return true,
        }
    }
}

#[test]
fn slow_and_idle_clients_do_not_starve_the_others() {
    let tmp = page();
    let server = Server::start(&tmp.path().join("dist"));
    let addr = server.addr;
    let start = Instant::now();
    let idle: Vec<TcpStream> = (0..200)
        .map(|_| TcpStream::connect_timeout(&addr, Duration::from_secs(1)).expect("idle socket"))
        .collect();
    // 20 clients sending a request head one byte every 5 s (at 0, 5 and 10 s).
    let slow: Vec<TcpStream> = (0..20)
        .map(|_| TcpStream::connect_timeout(&addr, Duration::from_secs(1)).expect("slow socket"))
        .collect();
    let mut dribblers: Vec<TcpStream> = slow.iter().map(|s| s.try_clone().unwrap()).collect();
    let dribble = std::thread::spawn(move || {
        for (k, byte) in b"GET".iter().enumerate() {
            if k > 0 {
                std::thread::sleep(Duration::from_secs(5));
            }
            for s in &mut dribblers {
                let _ = s.write_all(&[*byte]);
            }
        }
    });
    // Normal requests every 100 ms for 12 s, each timed from connect to the last byte.
    let mut worst = Duration::ZERO;
    let mut slow_ones = Vec::new();
    let mut probes = 0;
    while start.elapsed() < Duration::from_secs(12) {
        let t = Instant::now();
        let reply = get(addr, "/assets/engine.wasm");
        let took = t.elapsed();
        assert_eq!(reply.status, 200);
        probes += 1;
        worst = worst.max(took);
        if took >= Duration::from_millis(100) {
            slow_ones.push((start.elapsed(), took));
        }
        std::thread::sleep(Duration::from_millis(100).saturating_sub(took));
    }
    dribble.join().unwrap();
    eprintln!("{probes} requests beside 200 idle and 20 slow clients, the slowest in {worst:?}");
    // Every request within 100 ms; one may be late by a hiccup of a machine shared with other
    // work (the server answers in about a millisecond), but none by a stall (1 s).
    assert!(
        slow_ones.len() <= 1 && worst < Duration::from_secs(1),
        "{} of {probes} requests took 100 ms or more (worst {worst:?}): {slow_ones:?}",
        slow_ones.len()
    );
    // The header read timeout (10 s) has closed every one of them by now.
    let deadline = start + Duration::from_secs(14);
    let still_open = idle.iter().chain(&slow).filter(|s| !closed_by(s, deadline)).count();
    assert_eq!(still_open, 0, "clients that never finished a request head are still connected");
}
