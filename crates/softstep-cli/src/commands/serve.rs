//! `softstep serve`: serves the built sandbox page (`web/dist`, made by `scripts/build-web.sh`)
//! over HTTP on the loopback address, default http://127.0.0.1:8080.
//!
//! A small static file server on `std::net`: GET and HEAD only, files under the folder only, the
//! right content type for `.wasm` (browsers refuse to stream-compile it otherwise). Requests are
//! served one at a time on a few threads; the page is a handful of files.

use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use crate::error::{CliError, CliResult};

/// Arguments of `softstep serve`.
#[derive(clap::Args)]
pub struct Args {
    /// Port to listen on.
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to listen on (keep it on loopback unless you mean to share the page).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// The built page (default: web/dist of this checkout, or ./web/dist).
    #[arg(long, value_name = "DIR")]
    pub dir: Option<PathBuf>,
}

/// Where the built page is when `--dir` is not given.
fn default_dir() -> PathBuf {
    let here = PathBuf::from("web/dist");
    if here.join("index.html").is_file() {
        return here;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../web/dist")
}

pub fn main(args: Args) -> CliResult {
    let dir = args.dir.unwrap_or_else(default_dir);
    if !dir.join("index.html").is_file() {
        return Err(CliError::Input(format!(
            "{}: no built page here (index.html is missing); run `make demo` or scripts/build-web.sh first",
            dir.display()
        )));
    }
    let dir = Arc::new(dir.canonicalize().map_err(|e| CliError::file(&dir, e))?);
    let addr = format!("{}:{}", args.host, args.port);
    let listener =
        TcpListener::bind(&addr).map_err(|e| CliError::Input(format!("cannot listen on {addr}: {e}")))?;
    let url = format!("http://{}/", listener.local_addr().map_err(|e| CliError::Input(e.to_string()))?);
    println!("softstep sandbox: {url}  (serving {}; Ctrl-C stops)", dir.display());
    let _ = std::io::stdout().flush();
    let (tx, rx) = std::sync::mpsc::sync_channel::<TcpStream>(64);
    let rx = Arc::new(std::sync::Mutex::new(rx));
    for _ in 0..4 {
        let (rx, dir) = (Arc::clone(&rx), Arc::clone(&dir));
        std::thread::spawn(move || loop {
            let stream = match rx.lock().map(|r| r.recv()) {
                Ok(Ok(s)) => s,
                _ => return,
            };
            let _ = handle(stream, &dir);
        });
    }
    for stream in listener.incoming().flatten() {
        if tx.send(stream).is_err() {
            break;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn handle(mut stream: TcpStream, dir: &Path) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request = String::new();
    reader.read_line(&mut request)?;
    loop {
        let mut header = String::new();
        if reader.read_line(&mut header)? == 0 || header == "\r\n" || header == "\n" {
            break;
        }
    }
    let mut parts = request.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or("/"));
    if method != "GET" && method != "HEAD" {
        return respond(&mut stream, "405 Method Not Allowed", "text/plain", b"GET or HEAD only\n", true);
    }
    let Some(file) = resolve(dir, target) else {
        return respond(&mut stream, "404 Not Found", "text/plain", b"not found\n", method == "GET");
    };
    match std::fs::read(&file) {
        Ok(body) => respond(&mut stream, "200 OK", content_type(&file), &body, method == "GET"),
        Err(_) => respond(&mut stream, "404 Not Found", "text/plain", b"not found\n", method == "GET"),
    }
}

/// The file a request path names under `dir`, refusing anything that would leave it.
fn resolve(dir: &Path, target: &str) -> Option<PathBuf> {
    let path = target.split(['?', '#']).next().unwrap_or("/");
    let decoded = percent_decode(path)?;
    let mut file = dir.to_path_buf();
    for c in Path::new(decoded.trim_start_matches('/')).components() {
        match c {
            Component::Normal(part) => file.push(part),
            Component::CurDir => {}
            _ => return None,
        }
    }
    if file.is_dir() {
        file.push("index.html");
    }
    file.is_file().then_some(file)
}

fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn content_type(file: &Path) -> &'static str {
    match file.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "wasm" => "application/wasm",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "ico" => "image/x-icon",
        "txt" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

fn respond(
    stream: &mut TcpStream,
    status: &str,
    kind: &str,
    body: &[u8],
    with_body: bool,
) -> std::io::Result<()> {
    // Cross-origin isolated (the page loads nothing from elsewhere): the page's clock then
    // resolves microseconds, not Chromium's coarsened 0.1 ms, for its ms-per-frame plot.
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\n\
         Cross-Origin-Opener-Policy: same-origin\r\nCross-Origin-Embedder-Policy: require-corp\r\n\
         Connection: close\r\n\r\n",
        body.len()
    )?;
    if with_body {
        stream.write_all(body)?;
    }
    stream.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_stay_inside_the_folder() {
        let dir = std::env::temp_dir().join(format!("softstep-serve-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("assets")).unwrap();
        std::fs::write(dir.join("index.html"), "<p>hi</p>").unwrap();
        std::fs::write(dir.join("assets/a b.wasm"), [0u8, 97, 115, 109]).unwrap();
        assert_eq!(resolve(&dir, "/"), Some(dir.join("index.html")));
        assert_eq!(resolve(&dir, "/?preset=box-good"), Some(dir.join("index.html")));
        assert_eq!(resolve(&dir, "/assets/a%20b.wasm"), Some(dir.join("assets/a b.wasm")));
        assert_eq!(resolve(&dir, "/../Cargo.toml"), None);
        assert_eq!(resolve(&dir, "/%2e%2e/Cargo.toml"), None);
        assert_eq!(resolve(&dir, "/missing.js"), None);
        assert_eq!(content_type(Path::new("x.wasm")), "application/wasm");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
