//! The server's end of the stdio transport: lsp-server's framing and
//! messages, read by a reader of our own so that a document's text is
//! decoded once, straight into the `String` the server keeps.
//!
//! lsp-server's reader zero-fills a buffer for the frame, checks it as
//! UTF-8, then lets serde_json parse it into a `Value`, whose strings with
//! escapes (every line of a document ends in `\n`) are copied through a
//! scratch buffer that grows by doubling and then copied again. On a
//! 41 MB scene that took longer than reading the scene (docs/editors.md,
//! "Large scenes"), and serde's untagged `Message` copies every string
//! of the `Value` once more for each variant it tries. Here a large
//! `didOpen` or `didChange` frame is read in one pass into the fields the
//! server uses, its texts left raw (`RawValue`) and then unescaped with
//! `memchr` into a buffer of the right size; the message is built
//! directly. Any other message, and any text this decoder does not take
//! (a `\u` surrogate pair), goes to serde_json, which decodes or reports it
//! as before.

use std::io::{self, BufRead, Read};
use std::thread;

use crossbeam_channel::bounded;
use lsp_server::{Connection, Message};
use serde_json::value::RawValue;
use serde_json::Value;

/// Frames shorter than this are parsed by serde_json whole: only an
/// opened or replaced document's text makes a frame large.
const LARGE_FRAME: usize = 1 << 16;

/// The reader and writer threads of [`stdio`].
pub struct IoThreads {
    reader: thread::JoinHandle<io::Result<()>>,
    writer: thread::JoinHandle<io::Result<()>>,
}

impl IoThreads {
    /// Waits for both threads; the first error either met.
    pub fn join(self) -> io::Result<()> {
        let reader = self.reader.join();
        let writer = self.writer.join();
        for result in [reader, writer] {
            match result {
                Ok(r) => r?,
                Err(_) => return Err(io::Error::other("an I/O thread panicked")),
            }
        }
        Ok(())
    }
}

/// A connection over standard input and output, as
/// `lsp_server::Connection::stdio` makes one, with this module's reader.
pub fn stdio() -> io::Result<(Connection, IoThreads)> {
    let (writer_sender, writer_receiver) = bounded::<Message>(0);
    let writer = thread::Builder::new()
        .name("rayshade-lsp-writer".into())
        .spawn(move || {
            let mut stdout = io::stdout().lock();
            writer_receiver
                .into_iter()
                .try_for_each(|message| message.write(&mut stdout))
        })?;
    let (reader_sender, reader_receiver) = bounded::<Message>(0);
    let reader = thread::Builder::new()
        .name("rayshade-lsp-reader".into())
        .spawn(move || {
            widen_input_pipe();
            let mut stdin = io::stdin().lock();
            while let Some(frame) = read_frame(&mut stdin)? {
                let message = match decode(&frame) {
                    Ok(m) => m,
                    Err(e) => {
                        return Err(io::Error::new(
                            io::ErrorKind::InvalidData,
                            format!("malformed LSP payload: {e}"),
                        ))
                    }
                };
                drop(frame);
                let exit = matches!(&message, Message::Notification(n) if n.method == "exit");
                if reader_sender.send(message).is_err() || exit {
                    break;
                }
            }
            Ok(())
        })?;
    let connection = Connection {
        sender: writer_sender,
        receiver: reader_receiver,
    };
    Ok((connection, IoThreads { reader, writer }))
}

/// Asks for a 1 MiB pipe buffer on standard input when it is a pipe (the
/// default is 64 KiB, Linux's `pipe-max-size` allows 1 MiB): a document
/// opened by the client then crosses in 16 times fewer hand-overs between
/// the two processes. Anything else (a file, a socket, another system)
/// is left as it is.
fn widen_input_pipe() {
    #[cfg(target_os = "linux")]
    #[allow(unsafe_code)]
    // SAFETY: F_SETPIPE_SZ only resizes the kernel's buffer of the pipe
    // open as descriptor 0; on a descriptor that is not a pipe it fails
    // with EBADF and changes nothing. No memory of ours is touched.
    unsafe {
        libc::fcntl(0, libc::F_SETPIPE_SZ, 1 << 20);
    }
}

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, message)
}

/// The body of the next frame (`None` at the end of the input), framed as
/// lsp-server frames: header lines ending in CRLF, `Content-Length`
/// required, other headers ignored.
fn read_frame(input: &mut impl BufRead) -> io::Result<Option<Vec<u8>>> {
    let mut size = None;
    let mut line = String::new();
    loop {
        line.clear();
        if input.read_line(&mut line)? == 0 {
            return Ok(None);
        }
        let Some(header) = line.strip_suffix("\r\n") else {
            return Err(invalid(format!("malformed header: {line:?}")));
        };
        if header.is_empty() {
            break;
        }
        let Some((name, value)) = header.split_once(": ") else {
            return Err(invalid(format!("malformed header: {header:?}")));
        };
        if name.eq_ignore_ascii_case("Content-Length") {
            let n: usize = value
                .parse()
                .map_err(|e| invalid(format!("malformed Content-Length {value:?}: {e}")))?;
            size = Some(n);
        }
    }
    let size = size.ok_or_else(|| invalid("no Content-Length".into()))?;
    if size > crate::limits::MAX_LSP_MESSAGE {
        return Err(invalid(format!(
            "a message of {size} bytes (the limit is {})",
            crate::limits::MAX_LSP_MESSAGE
        )));
    }
    let mut body = Vec::new();
    body.try_reserve_exact(size)
        .map_err(|e| io::Error::new(io::ErrorKind::OutOfMemory, e.to_string()))?;
    crate::huge_pages::advise_vec(&body);
    input.take(size as u64).read_to_end(&mut body)?;
    if body.len() < size {
        return Err(io::Error::new(
            io::ErrorKind::UnexpectedEof,
            "the input ended inside a message",
        ));
    }
    Ok(Some(body))
}

/// The message of a frame's body.
fn decode(body: &[u8]) -> serde_json::Result<Message> {
    if body.len() >= LARGE_FRAME {
        if let Ok(frame) = serde_json::from_slice::<TextFrame>(body) {
            if let Some(message) = frame.into_message() {
                return Ok(message);
            }
        }
    }
    serde_json::from_slice(body)
}

/// A `didOpen` or `didChange` notification read in one pass, its texts
/// left as raw JSON; the parts of its parameters the server reads
/// (`DidOpenTextDocumentParams`, `DidChangeTextDocumentParams`) are kept,
/// the rest is skipped. Any other message fails to parse as this, or is
/// refused by [`TextFrame::into_message`], and goes to serde_json whole.
#[derive(serde::Deserialize)]
struct TextFrame<'a> {
    id: Option<Value>,
    method: String,
    #[serde(borrow)]
    params: TextParams<'a>,
}

#[derive(serde::Deserialize)]
#[serde(rename_all = "camelCase")]
struct TextParams<'a> {
    #[serde(borrow)]
    text_document: TextDocument<'a>,
    #[serde(borrow)]
    content_changes: Option<Vec<TextChange<'a>>>,
}

#[derive(serde::Deserialize)]
#[serde(rename_all = "camelCase")]
struct TextDocument<'a> {
    uri: Value,
    language_id: Option<Value>,
    version: Option<Value>,
    #[serde(borrow)]
    text: Option<&'a RawValue>,
}

#[derive(serde::Deserialize)]
#[serde(rename_all = "camelCase")]
struct TextChange<'a> {
    range: Option<Value>,
    range_length: Option<Value>,
    #[serde(borrow)]
    text: &'a RawValue,
}

impl TextFrame<'_> {
    fn into_message(self) -> Option<Message> {
        use lsp_types::notification::{DidChangeTextDocument, DidOpenTextDocument, Notification};
        let fits = match self.method.as_str() {
            DidOpenTextDocument::METHOD => self.params.content_changes.is_none(),
            DidChangeTextDocument::METHOD => self.params.text_document.text.is_none(),
            _ => false,
        };
        if self.id.is_some() || !fits {
            return None;
        }
        let document = self.params.text_document;
        let mut item = serde_json::Map::new();
        item.insert("uri".into(), document.uri);
        insert_some(&mut item, "languageId", document.language_id);
        insert_some(&mut item, "version", document.version);
        if let Some(text) = document.text {
            item.insert("text".into(), string_of(text)?);
        }
        let mut params = serde_json::Map::new();
        params.insert("textDocument".into(), Value::Object(item));
        if let Some(changes) = self.params.content_changes {
            let mut list = Vec::with_capacity(changes.len());
            for change in changes {
                let mut c = serde_json::Map::new();
                insert_some(&mut c, "range", change.range);
                insert_some(&mut c, "rangeLength", change.range_length);
                c.insert("text".into(), string_of(change.text)?);
                list.push(Value::Object(c));
            }
            params.insert("contentChanges".into(), Value::Array(list));
        }
        Some(Message::Notification(lsp_server::Notification {
            method: self.method,
            params: Value::Object(params),
        }))
    }
}

/// `value` under `key`, when there is one (an absent field stays absent).
fn insert_some(object: &mut serde_json::Map<String, Value>, key: &str, value: Option<Value>) {
    if let Some(v) = value {
        object.insert(key.into(), v);
    }
}

/// The string a raw JSON value holds: by [`unescape`] when it is a string
/// it decodes, by serde_json when it is another string, `None` when it is
/// not a string.
fn string_of(raw: &RawValue) -> Option<Value> {
    let literal = raw.get();
    if !literal.starts_with('"') {
        return None;
    }
    match unescape(literal) {
        Some(s) => Some(Value::String(s)),
        None => serde_json::from_str(literal).ok(),
    }
}

/// The string of a JSON string literal (with its quotes) that serde_json
/// has already checked, or `None` for one with a `\u` escape this does not
/// decode (a surrogate, paired or not), which serde_json then decodes.
fn unescape(literal: &str) -> Option<String> {
    let inner = literal.strip_prefix('"')?.strip_suffix('"')?;
    let bytes = inner.as_bytes();
    let mut out = Vec::new();
    out.try_reserve_exact(bytes.len()).ok()?;
    crate::huge_pages::advise_vec(&out);
    let mut at = 0;
    while let Some(k) = memchr::memchr(b'\\', &bytes[at..]) {
        out.extend_from_slice(&bytes[at..at + k]);
        let escape = at + k + 1;
        let decoded = match *bytes.get(escape)? {
            b'"' => b'"',
            b'\\' => b'\\',
            b'/' => b'/',
            b'b' => 0x08,
            b'f' => 0x0c,
            b'n' => b'\n',
            b'r' => b'\r',
            b't' => b'\t',
            b'u' => {
                let hex = inner.get(escape + 1..escape + 5)?;
                let code = u32::from_str_radix(hex, 16).ok()?;
                let c = char::from_u32(code)?;
                let mut utf8 = [0; 4];
                out.extend_from_slice(c.encode_utf8(&mut utf8).as_bytes());
                at = escape + 5;
                continue;
            }
            _ => return None,
        };
        out.push(decoded);
        at = escape + 1;
    }
    out.extend_from_slice(&bytes[at..]);
    // Whole characters were copied between escapes, and escapes decode to
    // whole characters.
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(body: &str) -> Vec<u8> {
        format!("Content-Length: {}\r\n\r\n{body}", body.len()).into_bytes()
    }

    /// A didOpen of `text`, large enough for the fast decoder.
    fn did_open(text: &str) -> String {
        serde_json::json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {
            "textDocument": {"uri": "file:///a.ray", "languageId": "rayshade", "version": 3, "text": text},
            "extra": [1, {"k": "v"}]}})
        .to_string()
    }

    /// The message as the server reads it: the parameters of a text
    /// notification typed, anything else as JSON.
    fn as_read(message: Message) -> String {
        match message {
            Message::Notification(n) if n.method == "textDocument/didOpen" => format!(
                "{:?}",
                serde_json::from_value::<lsp_types::DidOpenTextDocumentParams>(n.params)
            ),
            Message::Notification(n) if n.method == "textDocument/didChange" => format!(
                "{:?}",
                serde_json::from_value::<lsp_types::DidChangeTextDocumentParams>(n.params)
            ),
            other => serde_json::to_string(&other).unwrap_or_default(),
        }
    }

    fn fast_path_takes(body: &str) -> bool {
        serde_json::from_str::<TextFrame>(body)
            .ok()
            .and_then(TextFrame::into_message)
            .is_some()
    }

    #[test]
    fn large_messages_decode_as_serde_json_decodes_them() {
        let line = "sphere 1 0 0 0 /* \"é\" \\ \t \u{1F600} \u{7f} \u{1} */\r\n";
        let text = line.repeat(4000);
        let change =
            serde_json::json!({"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {
            "textDocument": {"uri": "file:///a.ray", "version": 4},
            "contentChanges": [{"text": text}, {"range": {"start": {"line": 0, "character": 0},
                "end": {"line": 0, "character": 1}}, "rangeLength": 1, "text": "x"}]}})
            .to_string();
        let cases = [
            (did_open(&text), true),
            (did_open(&format!("{text}\u{0}")), true),
            (change, true),
            // Escapes serde_json writes only when asked: \/ \b \f \u.
            (did_open(&text).replace("/*", "\\/*").replace("\\t", "\\b\\f\\u00e9\\u0041"), true),
            // A surrogate pair: this decoder leaves the text to serde_json.
            (did_open(&text).replace("\\t", "\\ud83d\\ude00"), true),
            // Not a text notification: serde_json's.
            (serde_json::json!({"jsonrpc": "2.0", "id": 7, "method": "x/y", "params": [text, 1.5e300, null]})
                .to_string(), false),
            (did_open(&text).replace("\"method\"", "\"id\":1,\"method\""), false),
        ];
        for (body, fast) in cases {
            assert!(body.len() >= LARGE_FRAME);
            assert_eq!(fast_path_takes(&body), fast, "{}", &body[..100]);
            let ours = decode(body.as_bytes()).expect("decodes");
            let theirs: Message = serde_json::from_str(&body).expect("serde_json decodes");
            assert_eq!(as_read(ours), as_read(theirs));
        }
    }

    #[test]
    fn long_strings_are_unescaped_here_and_surrogates_left_to_serde_json() {
        let text = "a\"b\\c/\u{8}\u{c}\n\r\t\u{0}\u{1f}é\u{1F600}".repeat(1000);
        assert_eq!(unescape(&serde_json::to_string(&text).unwrap()), Some(text));
        assert_eq!(unescape(r#""\/\u00e9\u0041""#).as_deref(), Some("/éA"));
        assert_eq!(unescape(r#""\ud83d\ude00""#), None);
    }

    #[test]
    fn bad_large_messages_are_errors_as_in_serde_json() {
        let text = "x".repeat(LARGE_FRAME);
        let good = did_open(&text);
        for bad in [
            good.replace("\"rayshade\"", "\"ray\\qshade\""),
            good.replace("xxxx", "\\ud800"),
            good[..good.len() - 1].to_string(),
            good.replace("\"version\":3", "\"version\":\"3\""),
        ] {
            assert_eq!(
                decode(bad.as_bytes()).is_ok(),
                serde_json::from_str::<Message>(&bad).is_ok(),
                "{}",
                &bad[..80]
            );
        }
        let mut not_utf8 = good.into_bytes();
        not_utf8[200] = 0xff;
        assert!(decode(&not_utf8).is_err());
    }

    #[test]
    fn frames_are_read_as_lsp_server_reads_them() {
        let mut input = frame("{\"a\":1}");
        input.extend(b"Content-Type: application/vscode-jsonrpc; charset=utf-8\r\ncontent-length: 2\r\n\r\n[]");
        let mut reader = io::Cursor::new(input);
        assert_eq!(
            read_frame(&mut reader).unwrap(),
            Some(b"{\"a\":1}".to_vec())
        );
        assert_eq!(read_frame(&mut reader).unwrap(), Some(b"[]".to_vec()));
        assert_eq!(read_frame(&mut reader).unwrap(), None);
        for bad in [
            &b"Content-Length: 5\n\n{}"[..],
            b"Content-Length: 10\r\n\r\n{}",
            b"X: 1\r\n\r\n{}",
            b"Content-Length: -1\r\n\r\n",
            b"Content-Length: 99999999999999\r\n\r\n",
        ] {
            assert!(read_frame(&mut io::Cursor::new(bad)).is_err(), "{bad:?}");
        }
    }
}
