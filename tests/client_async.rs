//! The async client: in-memory duplex streams with a scripted responder task (garbage, silence,
//! EOF), and a tokio-serial pty pair.

use std::time::Duration;

use khepera::client::{AsyncClient, ClientConfig, ErrorKind};
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};

/// Answers the n-th command line with `replies[n]` (`None` = say nothing); closes after them.
async fn respond<S: AsyncRead + AsyncWrite + Unpin>(
    mut io: S,
    replies: Vec<Option<&'static [u8]>>,
) {
    let mut line = Vec::new();
    let mut buf = [0u8; 64];
    let mut replies = replies.into_iter();
    loop {
        let n = match io.read(&mut buf).await {
            Ok(n) if n > 0 => n,
            _ => return,
        };
        for &b in &buf[..n] {
            if b != b'\n' && b != b'\r' {
                line.push(b);
                continue;
            }
            if line.is_empty() {
                continue;
            }
            line.clear();
            match replies.next() {
                Some(Some(reply)) => {
                    let _ = io.write_all(reply).await;
                }
                Some(None) => {}
                None => return,
            }
        }
    }
}

/// (name, the replies to successive H commands, what read_position must give).
type Case = (
    &'static str,
    Vec<Option<&'static [u8]>>,
    Result<(i32, i32), ErrorKind>,
);

fn config() -> ClientConfig {
    ClientConfig {
        base_timeout: Duration::from_millis(50),
        baud: 115_200,
        quiet: Duration::from_millis(10),
        ..ClientConfig::default()
    }
}

#[tokio::test]
async fn async_client_checks_retries_and_reports() {
    // Each case: the responder's replies to successive H commands, and what read_position gives.
    let cases: Vec<Case> = vec![
        ("good", vec![Some(b"h,1,2\r\n")], Ok((1, 2))),
        (
            "garbled then good",
            vec![Some(b"h,\xff1,2\r\n"), Some(b"h,3,4\r\n")],
            Ok((3, 4)),
        ),
        (
            "wrong letter then good",
            vec![Some(b"x,1\r\n"), Some(b"h,5,6\r\n")],
            Ok((5, 6)),
        ),
        (
            "silent",
            vec![None, None, None, None, None],
            Err(ErrorKind::Stalled),
        ),
        ("closed", vec![], Err(ErrorKind::Io)),
    ];
    for (name, replies, want) in cases {
        let (client_side, robot_side) = tokio::io::duplex(1024);
        let responder = tokio::spawn(respond(robot_side, replies));
        let mut client = AsyncClient::new(client_side, config()).await.expect(name);
        let got = client
            .read_position()
            .await
            .map(|h| (h.left, h.right))
            .map_err(|e| e.kind());
        assert_eq!(got, want, "{name}");
        drop(client);
        let _ = responder.await;
    }
}

#[tokio::test]
async fn async_client_over_a_tokio_serial_pty_pair() {
    let (master, slave) = tokio_serial::SerialStream::pair().expect("pty pair");
    let responder = tokio::spawn(respond(
        master,
        vec![
            Some(b"b,6.01,6.00\r\n"),
            Some(b"d\r\n"),
            Some(b"k,1,1,0,1,1,0\r\n"),
        ],
    ));
    let mut client = AsyncClient::new(slave, config()).await.expect("client");
    assert_eq!(client.version().await.expect("B").bios.to_string(), "6.01");
    client.set_speed(0, 0).await.expect("D");
    assert!(client.motion_status().await.expect("K").on_target());
    assert_eq!(
        client.set_speed(300, 0).await.unwrap_err().kind(),
        ErrorKind::Range
    );
    drop(client);
    let _ = responder.await;
}
