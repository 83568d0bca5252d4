//! `softstep serve`: serves the built sandbox page (`web/dist`, made by `scripts/build-web.sh`)
//! over HTTP on the loopback address, default http://127.0.0.1:8080.
//!
//! A static file server on hyper (HTTP/1.1) and tokio, meant to be left running while you work:
//!
//! - **GET and HEAD only**; anything else is `405` with `Allow: GET, HEAD`.
//! - **Files under the folder only**: `..`, a path that does not decode, or a symlink whose target
//!   lies outside the folder is refused (`400`, `403`); a directory serves its `index.html`; only
//!   regular files are read (a FIFO in the folder cannot hang a request).
//! - **Content types** by extension, `application/wasm` included (browsers refuse to
//!   stream-compile wasm otherwise), with `X-Content-Type-Options: nosniff` on every response so
//!   a browser never guesses another type.
//! - **Cross-origin isolated** (`Cross-Origin-Opener-Policy`/`-Embedder-Policy`; the page loads
//!   nothing from elsewhere): the page's clock then resolves microseconds, not Chromium's
//!   coarsened 0.1 ms, for its ms-per-frame plot.
//! - **Slow and idle clients cannot starve the others**: each connection is a task, not a thread;
//!   a client has [`HEADER_READ_TIMEOUT`] to send a whole request head (also between keep-alive
//!   requests), the head is at most [`MAX_HEAD_BYTES`] (`431`), its target at most
//!   [`MAX_TARGET_BYTES`] (`414`), at most [`MAX_CONNECTIONS`] connections are open at once
//!   (past that the kernel's backlog holds new ones until one closes), and a connection lives at
//!   most [`CONNECTION_LIFETIME`].
//!
//! Ctrl-C stops it (exit 130).

use std::convert::Infallible;
use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use bytes::Bytes;
use http_body_util::Full;
use hyper::body::Incoming;
use hyper::header::{HeaderValue, ALLOW, CACHE_CONTROL, CONTENT_TYPE};
use hyper::{Method, Request, Response, StatusCode};
use hyper_util::rt::{TokioIo, TokioTimer};

use crate::error::{CliError, CliResult};

/// How long a client may take to send a request's line and headers (nginx's
/// `client_header_timeout`); an idle keep-alive connection is closed after as long.
pub const HEADER_READ_TIMEOUT: Duration = Duration::from_secs(10);
/// The largest request head, request line and headers together (nginx: 4 buffers of 8 KiB).
pub const MAX_HEAD_BYTES: usize = 16 * 1024;
/// The longest request target (path and query), as nginx's 8 KiB request-line buffer.
pub const MAX_TARGET_BYTES: usize = 8 * 1024;
/// The most header fields a request may have.
pub const MAX_HEADERS: usize = 64;
/// The most connections served at once (the page is a handful of files; a browser opens ~6).
pub const MAX_CONNECTIONS: usize = 1024;
/// Connections the kernel holds for the server before it accepts them (nginx: 511).
pub const BACKLOG: u32 = 1024;
/// The longest a connection may stay open, so that a client that stops reading a response
/// cannot hold its place forever.
pub const CONNECTION_LIFETIME: Duration = Duration::from_secs(300);

/// Arguments of `softstep serve`.
#[derive(clap::Args)]
pub struct Args {
    /// Port to listen on (0: any free port; the address is printed).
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
    let root = Arc::new(dir.canonicalize().map_err(|e| CliError::file(&dir, e))?);
    let addr = format!("{}:{}", args.host, args.port);
    let cannot_listen = |e: std::io::Error| CliError::Input(format!("cannot listen on {addr}: {e}"));
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::Input(format!("cannot start the server: {e}")))?;
    let listener = runtime.block_on(listen(&addr)).map_err(cannot_listen)?;
    let url = format!("http://{}/", listener.local_addr().map_err(cannot_listen)?);
    let mut out = std::io::stdout().lock();
    writeln!(out, "softstep sandbox: {url}  (serving {}; Ctrl-C stops)", root.display())
        .and_then(|()| out.flush())
        .map_err(|e| CliError::Input(format!("standard output: {e}")))?;
    drop(out);
    runtime.block_on(async move {
        tokio::select! {
            () = accept_loop(listener, root) => {}
            _ = tokio::signal::ctrl_c() => {}
        }
    });
    // 128 + SIGINT, as a shell reports a program Ctrl-C ended.
    Ok(ExitCode::from(130))
}

/// A listening socket on `addr` (`host:port`) with room for [`BACKLOG`] connections not yet
/// accepted, so a burst of connections waits instead of being dropped.
async fn listen(addr: &str) -> std::io::Result<tokio::net::TcpListener> {
    let mut last = std::io::Error::new(std::io::ErrorKind::NotFound, "the host has no address");
    for a in tokio::net::lookup_host(addr).await? {
        let socket =
            if a.is_ipv4() { tokio::net::TcpSocket::new_v4()? } else { tokio::net::TcpSocket::new_v6()? };
        socket.set_reuseaddr(true)?;
        match socket.bind(a).and_then(|()| socket.listen(BACKLOG)) {
            Ok(listener) => return Ok(listener),
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// Accepts connections for ever, each served on its own task.
async fn accept_loop(listener: tokio::net::TcpListener, root: Arc<PathBuf>) {
    let places = Arc::new(tokio::sync::Semaphore::new(MAX_CONNECTIONS));
    loop {
        let Ok(place) = Arc::clone(&places).acquire_owned().await else { return };
        let stream = match listener.accept().await {
            Ok((stream, _)) => stream,
            // Out of file descriptors, or a connection reset before it was accepted: the
            // listener is still good, so wait a moment instead of spinning or giving up.
            Err(_) => {
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let _ = stream.set_nodelay(true);
        let root = Arc::clone(&root);
        tokio::spawn(async move {
            let service = hyper::service::service_fn(move |req| answer(req, Arc::clone(&root)));
            let connection = hyper::server::conn::http1::Builder::new()
                .timer(TokioTimer::new())
                .header_read_timeout(HEADER_READ_TIMEOUT)
                .max_header_size(MAX_HEAD_BYTES)
                .max_headers(MAX_HEADERS)
                .serve_connection(TokioIo::new(stream), service);
            // A broken or timed-out connection concerns that client only.
            let _ = tokio::time::timeout(CONNECTION_LIFETIME, connection).await;
            drop(place);
        });
    }
}

/// One request's response.
async fn answer(req: Request<Incoming>, root: Arc<PathBuf>) -> Result<Response<Full<Bytes>>, Infallible> {
    if req.method() != Method::GET && req.method() != Method::HEAD {
        let mut r = plain(StatusCode::METHOD_NOT_ALLOWED, "GET or HEAD only\n");
        r.headers_mut().insert(ALLOW, HeaderValue::from_static("GET, HEAD"));
        return Ok(r);
    }
    let target_len = req.uri().path_and_query().map_or(0, |p| p.as_str().len());
    if target_len > MAX_TARGET_BYTES {
        return Ok(plain(StatusCode::URI_TOO_LONG, "request target too long\n"));
    }
    let path = req.uri().path().to_owned();
    // File system calls block: off the connection tasks' threads.
    let found = tokio::task::spawn_blocking(move || {
        let file = resolve(&root, &path)?;
        std::fs::read(&file).map(|body| (body, content_type(&file))).map_err(|_| Refusal::Missing)
    })
    .await
    .unwrap_or(Err(Refusal::Missing));
    Ok(match found {
        Ok((body, kind)) => response(StatusCode::OK, kind, body),
        Err(Refusal::Missing) => plain(StatusCode::NOT_FOUND, "not found\n"),
        Err(Refusal::Outside) => plain(StatusCode::FORBIDDEN, "outside the served folder\n"),
        Err(Refusal::Malformed) => plain(StatusCode::BAD_REQUEST, "malformed path\n"),
    })
}

/// Why a request path names no file to serve.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Refusal {
    /// Nothing there, or not a regular file.
    Missing,
    /// It resolves (through a symlink) to a place outside the folder.
    Outside,
    /// Not valid percent-encoded UTF-8, or a `..`/root component.
    Malformed,
}

/// The regular file a request path names under `root` (canonical), following symlinks only as
/// far as they stay inside it; a directory names its `index.html`.
fn resolve(root: &Path, path: &str) -> Result<PathBuf, Refusal> {
    let decoded = percent_encoding::percent_decode_str(path).decode_utf8().map_err(|_| Refusal::Malformed)?;
    let mut file = root.to_path_buf();
    for c in Path::new(decoded.trim_start_matches('/')).components() {
        match c {
            Component::Normal(part) => file.push(part),
            Component::CurDir => {}
            _ => return Err(Refusal::Malformed),
        }
    }
    let inside = |p: &Path| -> Result<PathBuf, Refusal> {
        let real = p.canonicalize().map_err(|_| Refusal::Missing)?;
        if real.starts_with(root) {
            Ok(real)
        } else {
            Err(Refusal::Outside)
        }
    };
    let mut real = inside(&file)?;
    if real.is_dir() {
        real = inside(&real.join("index.html"))?;
    }
    if real.metadata().is_ok_and(|m| m.is_file()) {
        Ok(real)
    } else {
        Err(Refusal::Missing)
    }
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

fn plain(status: StatusCode, text: &'static str) -> Response<Full<Bytes>> {
    response(status, "text/plain; charset=utf-8", text.as_bytes().to_vec())
}

/// A response with the headers every response carries (hyper adds `Content-Length`, and drops
/// the body of a HEAD request's response).
fn response(status: StatusCode, kind: &'static str, body: Vec<u8>) -> Response<Full<Bytes>> {
    let mut r = Response::new(Full::new(Bytes::from(body)));
    *r.status_mut() = status;
    let h = r.headers_mut();
    h.insert(CONTENT_TYPE, HeaderValue::from_static(kind));
    h.insert("x-content-type-options", HeaderValue::from_static("nosniff"));
    h.insert(CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert("cross-origin-opener-policy", HeaderValue::from_static("same-origin"));
    h.insert("cross-origin-embedder-policy", HeaderValue::from_static("require-corp"));
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_stay_inside_the_folder() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(tmp.path().join("dist/assets")).unwrap();
        let dir = tmp.path().join("dist").canonicalize().unwrap();
        std::fs::write(dir.join("index.html"), "<p>hi</p>").unwrap();
        std::fs::write(dir.join("assets/a b.wasm"), [0u8, 97, 115, 109]).unwrap();
        std::fs::write(tmp.path().join("secret.txt"), "no").unwrap();
        assert_eq!(resolve(&dir, "/"), Ok(dir.join("index.html")));
        assert_eq!(resolve(&dir, "/assets/a%20b.wasm"), Ok(dir.join("assets/a b.wasm")));
        assert_eq!(resolve(&dir, "/../secret.txt"), Err(Refusal::Malformed));
        assert_eq!(resolve(&dir, "/%2e%2e/secret.txt"), Err(Refusal::Malformed));
        assert_eq!(resolve(&dir, "/%ff"), Err(Refusal::Malformed));
        assert_eq!(resolve(&dir, "/missing.js"), Err(Refusal::Missing));
        assert_eq!(resolve(&dir, "/assets"), Err(Refusal::Missing), "a folder without index.html");
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(tmp.path().join("secret.txt"), dir.join("leak.txt")).unwrap();
            std::os::unix::fs::symlink(tmp.path(), dir.join("up")).unwrap();
            std::os::unix::fs::symlink(dir.join("index.html"), dir.join("home.html")).unwrap();
            assert_eq!(resolve(&dir, "/leak.txt"), Err(Refusal::Outside));
            assert_eq!(resolve(&dir, "/up/secret.txt"), Err(Refusal::Outside));
            assert_eq!(resolve(&dir, "/home.html"), Ok(dir.join("index.html")), "a symlink inside is fine");
        }
        assert_eq!(content_type(Path::new("x.wasm")), "application/wasm");
    }
}
