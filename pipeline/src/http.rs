//! A small HTTP/1.1 server on std's sockets for `homeseek view`: one
//! request per connection, a thread per connection (bounded), size limits
//! and timeouts on everything a client sends. The collection server has
//! its own stack; this one serves one person's browser on loopback.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// Largest request head (request line and headers).
const MAX_HEAD: usize = 16 << 10;
/// Connections served at once; more wait in the listen queue.
const MAX_CONNECTIONS: usize = 32;

/// A request, as far as the viewer needs one.
pub struct Request {
    /// `GET`, `POST`, ...
    pub method: String,
    /// The path, without the query.
    pub path: String,
    /// Whether the client takes gzip.
    pub gzip: bool,
    /// The body.
    pub body: Vec<u8>,
}

/// A response.
pub struct Response {
    /// Status code.
    pub status: u16,
    /// `Content-Type`.
    pub content_type: &'static str,
    /// The body.
    pub body: Vec<u8>,
    /// Whether `body` is gzip-compressed.
    pub gzipped: bool,
}

impl Response {
    /// 200 with `body`.
    pub fn ok(content_type: &'static str, body: impl Into<Vec<u8>>) -> Self {
        Response {
            status: 200,
            content_type,
            body: body.into(),
            gzipped: false,
        }
    }

    /// A JSON error `{"error": why}` with `status`.
    pub fn error(status: u16, why: impl std::fmt::Display) -> Self {
        Response {
            status,
            content_type: "application/json",
            body: serde_json::json!({ "error": why.to_string() })
                .to_string()
                .into_bytes(),
            gzipped: false,
        }
    }
}

/// Serves `listener` forever with `handler`; bodies over `max_body` bytes
/// are refused with 413 before they are read.
pub fn serve(
    listener: TcpListener,
    max_body: usize,
    handler: Arc<dyn Fn(Request) -> Response + Send + Sync>,
) -> std::io::Result<()> {
    let active = Arc::new(AtomicUsize::new(0));
    for stream in listener.incoming() {
        let Ok(stream) = stream else { continue };
        while active.load(Ordering::Acquire) >= MAX_CONNECTIONS {
            std::thread::sleep(Duration::from_millis(5));
        }
        active.fetch_add(1, Ordering::AcqRel);
        let (handler, active) = (handler.clone(), active.clone());
        std::thread::spawn(move || {
            let _ = connection(stream, max_body, &*handler);
            active.fetch_sub(1, Ordering::AcqRel);
        });
    }
    Ok(())
}

fn connection(
    stream: TcpStream,
    max_body: usize,
    handler: &(dyn Fn(Request) -> Response + Send + Sync),
) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(15)))?;
    stream.set_write_timeout(Some(Duration::from_secs(30)))?;
    let mut reader = BufReader::new(stream.try_clone()?);
    match read_request(&mut reader, max_body) {
        Ok(req) => write_response(&stream, &handler(req)),
        Err(refusal) => {
            write_response(&stream, &refusal)?;
            // Closing with the refused body unread would reset the
            // connection, and a reset can destroy the answer before the
            // client reads it: finish sending, then drain what it still
            // sends (bounded in bytes and time).
            stream.shutdown(std::net::Shutdown::Write)?;
            stream.set_read_timeout(Some(Duration::from_secs(2)))?;
            let _ = std::io::copy(&mut reader.take(256 << 20), &mut std::io::sink());
            Ok(())
        }
    }
}

fn read_request(reader: &mut BufReader<TcpStream>, max_body: usize) -> Result<Request, Response> {
    let mut head = Vec::new();
    loop {
        let mut line = Vec::new();
        let n = reader
            .by_ref()
            .take((MAX_HEAD - head.len().min(MAX_HEAD)) as u64 + 1)
            .read_until(b'\n', &mut line)
            .map_err(|e| Response::error(400, format!("reading the request: {e}")))?;
        if n == 0 {
            return Err(Response::error(400, "the connection closed mid-request"));
        }
        head.extend_from_slice(&line);
        if head.len() > MAX_HEAD {
            return Err(Response::error(431, "the request head is over 16 KiB"));
        }
        if line == b"\r\n" || line == b"\n" {
            break;
        }
    }
    let head =
        String::from_utf8(head).map_err(|_| Response::error(400, "the head is not UTF-8"))?;
    let mut lines = head.lines();
    let mut first = lines.next().unwrap_or_default().split(' ');
    let (method, target) = match (first.next(), first.next()) {
        (Some(m), Some(t)) if !m.is_empty() && t.starts_with('/') => (m.to_string(), t),
        _ => return Err(Response::error(400, "malformed request line")),
    };
    let path = target.split('?').next().unwrap_or("/").to_string();
    let (mut length, mut gzip) = (0usize, false);
    for l in lines {
        let Some((k, v)) = l.split_once(':') else {
            continue;
        };
        let (k, v) = (k.trim().to_ascii_lowercase(), v.trim());
        match k.as_str() {
            "content-length" => {
                length = v
                    .parse()
                    .map_err(|_| Response::error(400, "bad Content-Length"))?;
            }
            "transfer-encoding" => {
                return Err(Response::error(411, "send a Content-Length, not chunked"));
            }
            "accept-encoding" => gzip = v.split(',').any(|e| e.trim().starts_with("gzip")),
            _ => {}
        }
    }
    if length > max_body {
        return Err(Response::error(
            413,
            format!("the body is {length} bytes, over the {max_body}-byte limit"),
        ));
    }
    let mut body = vec![0; length];
    reader
        .read_exact(&mut body)
        .map_err(|e| Response::error(400, format!("reading the body: {e}")))?;
    Ok(Request {
        method,
        path,
        gzip,
        body,
    })
}

fn write_response(mut stream: &TcpStream, r: &Response) -> std::io::Result<()> {
    let reason = match r.status {
        200 => "OK",
        400 => "Bad Request",
        404 => "Not Found",
        405 => "Method Not Allowed",
        409 => "Conflict",
        411 => "Length Required",
        413 => "Payload Too Large",
        422 => "Unprocessable Entity",
        431 => "Request Header Fields Too Large",
        _ => "Error",
    };
    let encoding = if r.gzipped {
        "Content-Encoding: gzip\r\n"
    } else {
        ""
    };
    write!(
        stream,
        "HTTP/1.1 {} {reason}\r\nContent-Type: {}\r\nContent-Length: {}\r\n{encoding}Cache-Control: no-store\r\nConnection: close\r\n\r\n",
        r.status,
        r.content_type,
        r.body.len()
    )?;
    stream.write_all(&r.body)?;
    stream.flush()
}
