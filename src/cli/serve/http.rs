//! The server's HTTP/1.1 framing: a request's head parsed by httparse (hyper's parser) within
//! fixed limits, its body read to its Content-Length, one request a connection, every answer
//! with its length and `Connection: close`. Small on purpose, so that every limit is its own:
//! the small synchronous server crates (tiny_http 0.12) read headers without a bound, and one
//! allocates the whole declared length of a body that never comes.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::time::Duration;

/// The most a request's head may hold (request line and headers), and its target.
pub const MAX_HEAD_BYTES: usize = 16 << 10;
pub const MAX_TARGET_BYTES: usize = 8 << 10;
/// The most headers a request may have.
const MAX_HEADERS: usize = 64;
/// The most a request's body may hold (`/set`'s override lines).
pub const MAX_BODY_BYTES: usize = 1 << 20;
/// How long a client may take to send its request.
const READ_TIMEOUT: Duration = Duration::from_secs(30);

/// A request as the routes see it.
pub struct Request {
    pub method: String,
    pub path: String,
    pub query: String,
    pub body: Vec<u8>,
}

/// An answer: status, content type, body, extra headers.
pub struct Reply {
    pub status: u16,
    pub kind: &'static str,
    pub body: Vec<u8>,
    pub headers: Vec<(&'static str, String)>,
}

impl Reply {
    pub fn new(status: u16, kind: &'static str, body: impl Into<Vec<u8>>) -> Reply {
        Reply { status, kind, body: body.into(), headers: Vec::new() }
    }

    /// Plain text, ending in a newline.
    /// A plain-text reply; an error's text cut and escaped as every message is
    /// ([`glint::names::shortened`]), however much of a request it quotes.
    pub fn text(status: u16, body: impl Into<String>) -> Reply {
        let body = body.into();
        let mut body = if status >= 400 { glint::names::shortened(&body) } else { body };
        if !body.ends_with('\n') {
            body.push('\n');
        }
        Reply::new(status, "text/plain; charset=utf-8", body)
    }

    pub fn with(mut self, name: &'static str, value: impl Into<String>) -> Reply {
        self.headers.push((name, value.into()));
        self
    }
}

fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        411 => "Length Required",
        413 => "Content Too Large",
        414 => "URI Too Long",
        431 => "Request Header Fields Too Large",
        500 => "Internal Server Error",
        503 => "Service Unavailable",
        _ => "",
    }
}

/// Writes `reply` (without its body for a HEAD request).
pub fn write_reply(stream: &mut TcpStream, reply: &Reply, head_only: bool) -> io::Result<()> {
    let mut head = format!(
        "HTTP/1.1 {} {}\r\nContent-Type: {}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n",
        reply.status,
        reason(reply.status),
        reply.kind,
        reply.body.len()
    );
    for (name, value) in &reply.headers {
        head.push_str(&format!("{name}: {value}\r\n"));
    }
    head.push_str("\r\n");
    stream.write_all(head.as_bytes())?;
    if !head_only {
        stream.write_all(&reply.body)?;
    }
    stream.flush()
}

/// Reads one request; `Err` holds the answer to a bad one (`None`: the client went away).
pub fn read_request(stream: &mut TcpStream) -> Result<Request, Option<Reply>> {
    let _ = stream.set_read_timeout(Some(READ_TIMEOUT));
    let mut buf: Vec<u8> = Vec::with_capacity(4096);
    let mut chunk = [0u8; 4096];
    let (request, head_len, length) = loop {
        let n = match stream.read(&mut chunk) {
            Ok(0) => return Err(None),
            Ok(n) => n,
            Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {
                return Err(Some(Reply::text(408, "the request took too long to arrive")))
            }
            Err(_) => return Err(None),
        };
        buf.extend_from_slice(&chunk[..n]);
        let mut headers = [httparse::EMPTY_HEADER; MAX_HEADERS];
        let mut parsed = httparse::Request::new(&mut headers);
        match parsed.parse(&buf) {
            Ok(httparse::Status::Complete(len)) => {
                let length = body_length(parsed.headers)?;
                let target = parsed.path.unwrap_or("/");
                if target.len() > MAX_TARGET_BYTES {
                    return Err(Some(Reply::text(
                        414,
                        format!("a target of at most {MAX_TARGET_BYTES} bytes"),
                    )));
                }
                let expects = parsed.headers.iter().any(|h| {
                    h.name.eq_ignore_ascii_case("expect") && h.value.eq_ignore_ascii_case(b"100-continue")
                });
                let (path, query) = target.split_once('?').unwrap_or((target, ""));
                let request = Request {
                    method: parsed.method.unwrap_or("").to_string(),
                    path: path.to_string(),
                    query: query.to_string(),
                    body: Vec::new(),
                };
                if expects && length > 0 {
                    let _ = stream.write_all(b"HTTP/1.1 100 Continue\r\n\r\n");
                }
                break (request, len, length);
            }
            Ok(httparse::Status::Partial) => {
                let line_done = buf.windows(2).any(|w| w == b"\r\n");
                if !line_done && buf.len() > MAX_TARGET_BYTES {
                    return Err(Some(Reply::text(
                        414,
                        format!("a target of at most {MAX_TARGET_BYTES} bytes"),
                    )));
                }
                if buf.len() > MAX_HEAD_BYTES {
                    return Err(Some(Reply::text(
                        431,
                        format!("a request head of at most {MAX_HEAD_BYTES} bytes"),
                    )));
                }
            }
            Err(httparse::Error::TooManyHeaders) => {
                return Err(Some(Reply::text(431, format!("at most {MAX_HEADERS} headers"))))
            }
            Err(e) => return Err(Some(Reply::text(400, format!("not an HTTP request: {e}")))),
        }
    };
    let mut request = request;
    let mut body = buf.split_off(head_len.min(buf.len()));
    body.truncate(length);
    if body.len() < length {
        let mut rest = vec![0u8; length - body.len()];
        if stream.read_exact(&mut rest).is_err() {
            return Err(Some(Reply::text(400, format!("the body ended before its {length} bytes"))));
        }
        body.extend_from_slice(&rest);
    }
    request.body = body;
    Ok(request)
}

/// The body's length from the headers: `Content-Length`, within [`MAX_BODY_BYTES`].
fn body_length(headers: &[httparse::Header]) -> Result<usize, Option<Reply>> {
    if headers.iter().any(|h| h.name.eq_ignore_ascii_case("transfer-encoding")) {
        return Err(Some(Reply::text(411, "send the body with a Content-Length")));
    }
    let mut lengths = headers.iter().filter(|h| h.name.eq_ignore_ascii_case("content-length"));
    let Some(h) = lengths.next() else { return Ok(0) };
    if lengths.next().is_some() {
        return Err(Some(Reply::text(400, "more than one Content-Length")));
    }
    let text = std::str::from_utf8(h.value).unwrap_or("").trim();
    let too_big = || Some(Reply::text(413, format!("a body of at most {MAX_BODY_BYTES} bytes")));
    match text.parse::<u64>() {
        Ok(n) if n > MAX_BODY_BYTES as u64 => Err(too_big()),
        Ok(n) => Ok(n as usize),
        // All digits but beyond 64 bits: absurdly large, not malformed.
        Err(_) if !text.is_empty() && text.bytes().all(|b| b.is_ascii_digit()) => Err(too_big()),
        Err(_) => Err(Some(Reply::text(
            400,
            format!("Content-Length \"{}\" is not a number", glint::names::quote(text)),
        ))),
    }
}

/// The value of `key` in a query string, percent-decoded.
pub fn query(q: &str, key: &str) -> Option<String> {
    q.split('&').find_map(|kv| {
        let (k, v) = kv.split_once('=').unwrap_or((kv, ""));
        (k == key).then(|| glint::names::percent_decode(v, true))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn queries_are_split_and_decoded() {
        assert_eq!(query("x=1&layer=a%20b+c", "layer").as_deref(), Some("a b c"));
        assert_eq!(query("x=1&y", "y").as_deref(), Some(""));
        assert_eq!(query("x=%zz%4", "x").as_deref(), Some("%zz%4"));
        assert_eq!(query("", "x"), None);
    }
}
