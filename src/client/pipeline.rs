//! Pipelining: several commands sent back to back, their replies matched in order.

use std::io;
use std::time::{Duration, Instant};

use khepera_protocol::{Command, Response};

use super::engine::{classify, Line};
use super::error::{ClientError, Result};
use super::idempotency::{idempotency, Idempotency};
use super::sync::Client;
use super::transport::Transport;

impl<T: Transport> Client<T> {
    /// Sends all `commands` back to back, then reads their replies in order (spec 2.3: the
    /// firmware answers pipelined commands strictly in order). Each line is judged against the
    /// next unanswered command; a well-formed reply to a later command means the ones before it
    /// lost theirs. No retry; see [`Client::pipeline`] for the retrying form.
    pub fn pipeline_once(&mut self, commands: &[Command]) -> Vec<Result<Response>> {
        let mut results: Vec<Option<Result<Response>>> =
            (0..commands.len()).map(|_| None).collect();
        let mut bytes = Vec::new();
        let mut sent: Vec<(usize, String)> = Vec::new();
        for (i, c) in commands.iter().enumerate() {
            match self.engine.encode(c) {
                Ok(_) if c.kind().is_none() => {
                    results[i] = Some(Err(ClientError::Usage {
                        command: c.to_line().unwrap_or_default(),
                        problem: "tools cannot be pipelined".into(),
                    }))
                }
                Ok((line, b)) => {
                    bytes.extend_from_slice(&b);
                    sent.push((i, line));
                }
                Err(e) => results[i] = Some(Err(e)),
            }
        }
        let mut failure = self
            .drain()
            .and_then(|()| self.transport.send(&bytes))
            .err();
        let mut next = 0;
        let mut deadline = Instant::now()
            + sent
                .iter()
                .map(|(i, _)| self.engine.config.timeout_for(&commands[*i]))
                .sum::<Duration>();
        while failure.is_none() && next < sent.len() {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            let n = match self.transport.recv(&mut self.buf, deadline - now) {
                Ok(0) => break,
                Ok(n) => n,
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            };
            self.engine.silent = 0;
            self.engine.decoder.push(&self.buf[..n]);
            while next < sent.len() {
                let Some(raw) = self.engine.decoder.next_line() else {
                    break;
                };
                let (slot, line) = &sent[next];
                match classify(raw, &commands[*slot]) {
                    Line::Banner(banner) => {
                        self.engine.restarts += 1;
                        for (slot, line) in &sent[next..] {
                            results[*slot] = Some(Err(ClientError::Restarted {
                                command: line.clone(),
                                banner: banner.clone(),
                            }));
                        }
                        next = sent.len();
                    }
                    Line::Stale(text) => {
                        let later = (next + 1..sent.len()).find_map(|k| {
                            match classify(Ok(text.clone()), &commands[sent[k].0]) {
                                Line::Answer(r) => Some((k, r)),
                                _ => None,
                            }
                        });
                        // Otherwise a stale reply from before the pipeline: skipped.
                        if let Some((k, response)) = later {
                            for (slot, line) in &sent[next..k] {
                                results[*slot] = Some(Err(ClientError::BadReply {
                                    command: line.clone(),
                                    reply: "<nothing>".into(),
                                    problem: "a later command's reply came first".into(),
                                    attempts: 1,
                                }));
                            }
                            results[sent[k].0] = Some(Ok(response));
                            next = k + 1;
                        }
                    }
                    other => {
                        results[*slot] = Some(line_result(other, line));
                        next += 1;
                    }
                }
                deadline = Instant::now()
                    + sent
                        .get(next)
                        .map(|(i, _)| self.engine.config.timeout_for(&commands[*i]))
                        .unwrap_or_default();
            }
        }
        for (slot, line) in &sent[next..] {
            results[*slot] = Some(Err(match &failure {
                Some(e) => ClientError::Io {
                    command: line.clone(),
                    source: io::Error::new(e.kind(), e.to_string()),
                },
                None => ClientError::Timeout {
                    command: line.clone(),
                    timeout: self.engine.config.timeout_for(&commands[*slot]),
                    attempts: 1,
                },
            }));
        }
        if failure.is_none() {
            let _ = self.drain();
        }
        results
            .into_iter()
            .map(|r| {
                r.unwrap_or_else(|| {
                    Err(ClientError::Usage {
                        command: String::new(),
                        problem: "no result".into(),
                    })
                })
            })
            .collect()
    }

    /// [`Client::pipeline_once`], then every idempotent command whose pipelined reply was
    /// missing, garbled or mismatched is retried alone through [`Client::execute`].
    pub fn pipeline(&mut self, commands: &[Command]) -> Vec<Result<Response>> {
        let mut results = self.pipeline_once(commands);
        for (command, result) in commands.iter().zip(results.iter_mut()) {
            let retry = matches!(
                result,
                Err(ClientError::Timeout { .. }
                    | ClientError::BadReply { .. }
                    | ClientError::CommandNotFound { .. }
                    | ClientError::Protocol { .. })
            ) && idempotency(command) == Idempotency::Idempotent;
            if retry {
                *result = self.execute(command);
            }
        }
        results
    }
}

/// The result a classified line gives the command `line` (banners and stale lines are handled by
/// the caller).
fn line_result(judged: Line, line: &str) -> Result<Response> {
    match judged {
        Line::Answer(r) => Ok(r),
        Line::NotFound => Err(ClientError::CommandNotFound {
            command: line.to_string(),
        }),
        Line::Error(message) => Err(ClientError::Protocol {
            command: line.to_string(),
            message,
        }),
        Line::Garbled { text, problem } => Err(ClientError::BadReply {
            command: line.to_string(),
            reply: text,
            problem,
            attempts: 1,
        }),
        Line::Banner(text) | Line::Stale(text) => Err(ClientError::BadReply {
            command: line.to_string(),
            reply: text,
            problem: "not an answer to this command".into(),
            attempts: 1,
        }),
    }
}
