//! Several robots in one world, one pty each, through the real binary.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Barrier};
use std::time::Duration;

use crate::common::{binary, Client, Emu, TempDir};

/// A running multi-robot emulator: robot k's link is `links[k - 1]` (its TCP address
/// `tcp[k - 1]` with `--tcp`); SIGTERM on drop.
struct Fleet {
    child: Child,
    links: Vec<PathBuf>,
    tcp: Vec<String>,
    dir: TempDir,
}

impl Fleet {
    /// Starts `khepera-emu --link DIR/robot --truth DIR/truth.csv` with `args` and reads the
    /// `robot K PTY LINK` lines (and the `tcp K ADDR` lines with `--tcp`).
    fn start(robots: usize, args: &[&str]) -> Fleet {
        let dir = TempDir::new("multi");
        let mut child = Command::new(binary())
            .arg("--link")
            .arg(dir.path().join("robot"))
            .arg("--truth")
            .arg(dir.path().join("truth.csv"))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("starting khepera-emu");
        let mut out = BufReader::new(child.stdout.take().expect("stdout"));
        let mut links = Vec::new();
        for k in 1..=robots {
            let mut line = String::new();
            out.read_line(&mut line).expect("a robot line");
            let words: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(words.len(), 4, "{line:?}");
            assert_eq!((words[0], words[1]), ("robot", k.to_string().as_str()));
            let link = PathBuf::from(words[3]);
            assert_eq!(link, dir.path().join(format!("robot-{k}")));
            assert_eq!(std::fs::read_link(&link).unwrap(), PathBuf::from(words[2]));
            links.push(link);
        }
        let mut tcp = Vec::new();
        for k in (1..=robots).filter(|_| args.contains(&"--tcp")) {
            let mut line = String::new();
            out.read_line(&mut line).expect("a tcp line");
            let words: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(words[..2], ["tcp", k.to_string().as_str()], "{line:?}");
            tcp.push(words[2].to_string());
        }
        std::thread::spawn(move || for _ in out.lines() {});
        Fleet {
            child,
            links,
            tcp,
            dir,
        }
    }

    fn file(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
}

impl Drop for Fleet {
    fn drop(&mut self) {
        let pid = nix::unistd::Pid::from_raw(self.child.id() as i32);
        let _ = nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM);
        let _ = self.child.wait();
    }
}

/// Runs `work(k, client)` for every robot in its own thread, all ports opened first, then each
/// client synced; returns what each returns.
fn in_parallel<T: Send + 'static>(
    links: &[PathBuf],
    work: impl Fn(usize, &mut Client) -> T + Send + Sync + 'static,
) -> Vec<T> {
    let work = Arc::new(work);
    let barrier = Arc::new(Barrier::new(links.len()));
    let handles: Vec<_> = links
        .iter()
        .enumerate()
        .map(|(k, link)| {
            let (link, work, barrier) = (link.clone(), Arc::clone(&work), Arc::clone(&barrier));
            std::thread::spawn(move || {
                let mut c = Client::open(&link);
                barrier.wait(); // every port open before the first command
                c.sync();
                work(k, &mut c)
            })
        })
        .collect();
    handles
        .into_iter()
        .map(|h| h.join().expect("client thread"))
        .collect()
}

/// An ARENA file `rows` × `cols`, free but for `set` (0-based row, column, code).
fn arena_file(dir: &Path, rows: usize, cols: usize, set: &[(usize, usize, i32)]) -> String {
    let mut m = vec![vec!["0".to_string(); cols]; rows];
    for &(r, c, v) in set {
        m[r][c] = v.to_string();
    }
    let text: Vec<String> = m.iter().map(|r| r.join(" ")).collect();
    let path = dir.join("arena.txt");
    std::fs::write(&path, text.join("\n")).unwrap();
    path.to_string_lossy().into_owned()
}

fn numbers(reply: &str) -> Vec<i64> {
    reply
        .split(',')
        .skip(1)
        .map(|v| v.parse().expect("a number"))
        .collect()
}

#[test]
fn two_clients_on_two_ptys_never_see_each_others_replies() {
    let fleet = Fleet::start(
        2,
        &[
            "--robots",
            "2",
            "--clock",
            "link",
            "--no-pacing",
            "--seed",
            "5",
        ],
    );
    let got = in_parallel(&fleet.links, |k, c| {
        let mine = format!("h,{0},{0}", 111 * (k + 1));
        assert_eq!(c.ask(&format!("G,{0},{0}", 111 * (k + 1))), "g");
        let mut seen = Vec::new();
        for round in 0..20 {
            // Pipelined bursts: 5 commands written at once, then 5 replies read.
            c.send("H\nH\nH\nH\nH\n".as_bytes());
            for _ in 0..5 {
                seen.push(c.line());
            }
            assert!(seen.iter().all(|l| *l == mine), "round {round}: {seen:?}");
        }
        seen.len()
    });
    assert_eq!(got, vec![100, 100]);
}

#[test]
fn two_robots_driven_head_on_stop_at_contact_and_see_each_other() {
    let dir = TempDir::new("arena");
    let world = arena_file(dir.path(), 300, 600, &[(150, 150, -360), (150, 450, -180)]);
    let fleet = Fleet::start(
        2,
        &[
            "--world",
            &world,
            "--clock",
            "link",
            "--no-pacing",
            "--seed",
            "2",
        ],
    );
    let fronts = in_parallel(&fleet.links, |_, c| {
        assert_eq!(c.ask("D,5,5"), "d");
        // 40 mm/s each from 300 mm apart: contact after about 2.9 s of simulated time.
        for _ in 0..2000 {
            let n = numbers(&c.ask("N"));
            if n[2] > 250 && n[3] > 250 {
                let still = numbers(&c.ask("H"));
                for _ in 0..40 {
                    c.ask("N");
                }
                return (n, still, numbers(&c.ask("H")));
            }
        }
        panic!("never saw the other robot");
    });
    let bodies = std::fs::read_to_string(fleet.file("truth.bodies.csv")).unwrap();
    let last = |robot: &str| -> (f64, f64) {
        let row = bodies
            .lines()
            .rfind(|l| l.split(',').nth(1) == Some("robot") && l.split(',').nth(2) == Some(robot))
            .expect("a robot row");
        let f: Vec<f64> = row
            .split(',')
            .skip(3)
            .take(2)
            .map(|v| v.parse().unwrap())
            .collect();
        (f[0], f[1])
    };
    let (a, b) = (last("1"), last("2"));
    let gap = (b.0 - a.0).hypot(b.1 - a.1);
    assert!((70.0..70.6).contains(&gap), "gap {gap}: {a:?} {b:?}");
    for (k, (n, before, after)) in fronts.iter().enumerate() {
        assert!(n[6] < 100 && n[7] < 100, "robot {}: {n:?}", k + 1);
        // Stopped at contact, the wheels slip: the counters creep on, 10–20 % of the command.
        let crept = after[0] - before[0];
        assert!(
            crept > 0 && crept < 300,
            "robot {}: {before:?} → {after:?}",
            k + 1
        );
    }
}

#[test]
fn a_link_clock_run_with_two_clients_replays_whatever_their_timing() {
    let run = |delay_ms: u64| -> Vec<String> {
        let fleet = Fleet::start(
            2,
            &[
                "--robots",
                "2",
                "--world",
                "fig15",
                "--clock",
                "link",
                "--no-pacing",
                "--seed",
                "9",
                // Generous against a loaded machine: the clients' pauses (up to 100 ms) stay
                // well inside it.
                "--quiet-ms",
                "500",
            ],
        );
        let script: &'static [&'static str] =
            &["D,12,-4", "N", "H", "N", "E", "C,300,900", "N", "H"];
        let transcripts = in_parallel(&fleet.links, move |k, c| {
            if k == 1 {
                std::thread::sleep(Duration::from_millis(delay_ms));
            }
            let mut text = String::new();
            for round in 0..6 {
                let burst: String = script.iter().map(|l| format!("{l}\n")).collect();
                c.send(burst.as_bytes());
                for _ in 0..script.len() {
                    text.push_str(&c.line());
                    text.push('\n');
                }
                if k == 0 && round == 2 {
                    std::thread::sleep(Duration::from_millis(delay_ms));
                }
            }
            text
        });
        let truth = std::fs::read_to_string(fleet.file("truth.csv")).unwrap();
        assert_eq!(
            truth.lines().count(),
            1 + 2 + 2 * 6 * 8,
            "every command logged"
        );
        transcripts
    };
    let first = run(0);
    assert_eq!(run(100), first, "bit for bit, robot 2 starting 100 ms late");
    assert!(first[0] != first[1], "the robots answer differently");
}

#[test]
fn a_robot_pushes_a_ball_along_a_wall_through_its_pty() {
    let dir = TempDir::new("ball");
    // 700 × 200 mm: a ball (radius 32 mm) with its centre 33 mm above the bottom wall, the
    // robot behind it 36 mm above the wall, facing +x.
    let world = arena_file(
        dir.path(),
        200,
        700,
        &[(200 - 33, 150, 3), (200 - 36, 70, -360)],
    );
    let emu = Emu::with_truth(&[
        "--world",
        &world,
        "--clock",
        "link",
        "--no-pacing",
        "--seed",
        "4",
    ]);
    let mut c = emu.client();
    assert_eq!(c.ask("D,10,10"), "d");
    // 80 mm/s; about 50 ms of link time an N exchange: 12 s of simulated time, the ball needs
    // about 6.5 s to reach the end wall.
    let mut front = Vec::new();
    for _ in 0..230 {
        front = numbers(&c.ask("N"));
    }
    let bodies = std::fs::read_to_string(emu.dir.path().join("truth.bodies.csv")).unwrap();
    let rows = |kind: &str| -> Vec<(f64, f64)> {
        bodies
            .lines()
            .filter(|l| l.split(',').nth(1) == Some(kind))
            .map(|l| {
                let f: Vec<f64> = l
                    .split(',')
                    .skip(3)
                    .take(2)
                    .map(|v| v.parse().unwrap())
                    .collect();
                (f[0], f[1])
            })
            .collect()
    };
    let (ball, robot) = (rows("ball"), rows("robot"));
    let (start, end) = (ball[0], *ball.last().unwrap());
    assert!(
        (start.0 - 150.5).abs() < 0.1 && (start.1 - 32.5).abs() < 0.1,
        "{start:?}"
    );
    assert!(end.0 > 700.0 - 34.0, "pushed to the end wall: {end:?}");
    assert!(ball.len() > 20, "it moved in many steps: {}", ball.len());
    assert!(
        ball.iter()
            .all(|b| (b.1 - start.1).abs() < 3.0 && b.1 > 31.49 && b.0 < 668.6),
        "along the wall, never into it: {ball:?}"
    );
    let last_robot = *robot.last().unwrap();
    assert!(
        last_robot.0 < end.0,
        "the robot stays behind it: {last_robot:?}"
    );
    // Pressing on the ball: the front sensors see it (grey 25, a weak echo) where it is now.
    assert!(front[2] > 60 && front[3] > 60, "{front:?}");
}

#[test]
fn tcp_gives_each_robot_the_next_port() {
    let free = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = free.local_addr().unwrap().port();
    drop(free);
    let fleet = Fleet::start(
        2,
        &[
            "--robots",
            "2",
            "--clock",
            "link",
            "--no-pacing",
            "--seed",
            "1",
            "--tcp",
            &port.to_string(),
        ],
    );
    let want: Vec<String> = (0..2).map(|k| format!("127.0.0.1:{}", port + k)).collect();
    assert_eq!(fleet.tcp, want);
    for (k, addr) in fleet.tcp.iter().enumerate() {
        let mut s = std::net::TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(crate::common::TIMEOUT)).unwrap();
        let n = 100 * (k + 1);
        std::io::Write::write_all(&mut s, format!("G,{n},{n}\nH\n").as_bytes()).unwrap();
        let mut r = BufReader::new(s);
        let mut lines = [String::new(), String::new()];
        for l in &mut lines {
            r.read_line(l).unwrap();
        }
        assert_eq!(
            lines,
            ["g\r\n".to_string(), format!("h,{n},{n}\r\n")],
            "robot {}",
            k + 1
        );
    }
    // Robot 1's pty sees its own counters, not robot 2's.
    let mut c = Client::open(&fleet.links[0]);
    c.sync();
    assert_eq!(c.ask("H"), "h,100,100");
}
