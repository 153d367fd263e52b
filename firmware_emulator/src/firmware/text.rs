//! The firmware's texts: the power-on banner, `help`, `list` and the other multi-line tools
//! (spec 1.4, 2.2 and 7).

use khepera_protocol::FirmwareVersion;

/// The banner printed at power-on and after `restart`, each line ending in CR LF. It follows the
/// Khepera II's layout (spec 1.4), with the BIOS revision `B` reports, but names the emulator
/// and its version, so nobody mistakes it for a robot.
pub fn banner(bios: FirmwareVersion) -> String {
    let lines = [
        String::new(),
        "khepera-emu: Khepera II firmware emulation (uKOS-style banner)".into(),
        format!(
            "ROM of minirobot KII emulated by khepera-emu {}, Rev. {bios}",
            env!("CARGO_PKG_VERSION")
        ),
        "Serial Communication Protocol".into(),
    ];
    lines.iter().map(|l| format!("{l}\r\n")).collect()
}

fn crlf(lines: &[&str]) -> String {
    lines.iter().map(|l| format!("{l}\r\n")).collect()
}

/// `k-team` (and `k team`): who made the robot.
pub fn k_team() -> String {
    crlf(&[
        "K-Team S.A., Ch. de Vuasset, CP 111, 1028 Preverenges, Switzerland",
        "http://www.k-team.com, info@k-team.com",
        "Khepera II emulated by khepera-emu (no K-Team code)",
    ])
}

/// `net`: the turrets on the extension net. None is fitted on the emulated robot.
pub fn net() -> String {
    crlf(&["Turrets on the extension net:", "No turret fitted"])
}

/// `memory`: memory usage, in the layout of the kMatlab readme's sample session.
pub fn memory() -> String {
    crlf(&[
        "First free ROM address:   16'00012490, used 57%",
        "First free RAM 1 address: 16'001243F4, used 13%",
        "First free RAM 2 address: 16'001A0000, used 0%",
    ])
}

/// `process`: the processes the firmware runs.
pub fn process() -> String {
    crlf(&[
        "Process N. 00000000  IDLE process",
        "Process N. 00000001  Serial Communication Protocol",
        "Process N. 00000002  Motion controller",
        "Process N. 00000003  IR sensors",
    ])
}

/// The protocol modules as `list` prints them (`PRxx` protocol commands, `TOxx` tools).
pub const MODULES: [(&str, &str); 26] = [
    ("PR00", "A  Configure the speed PID controller"),
    ("PR01", "B  Read software version"),
    ("PR02", "C  Set a position to be reached"),
    ("PR03", "D  Set speed"),
    ("PR04", "E  Read speed"),
    ("PR05", "F  Configure the position PID controller"),
    ("PR06", "G  Set position to the position counter"),
    ("PR07", "H  Read position"),
    ("PR08", "I  Read A/D input"),
    ("PR09", "J  Configure the speed profile controller"),
    ("PR10", "K  Read the status of the motion controller"),
    ("PR11", "L  Change LED state"),
    ("PR12", "N  Read proximity sensors"),
    ("PR13", "O  Read ambient light sensors"),
    ("PR14", "P  Set PWM"),
    ("PR15", "R  Read a byte on the extension bus"),
    ("PR16", "T  Send a message to an extension turret"),
    ("PR17", "W  Write a byte on the extension bus"),
    ("TO00", "help     Help on a module"),
    ("TO01", "list     List the modules"),
    ("TO02", "restart  Restart the system"),
    ("TO03", "serial   Change the serial line speed"),
    ("TO04", "k-team   About K-Team"),
    ("TO05", "net      List the turrets on the extension net"),
    ("TO06", "memory   Memory usage"),
    ("TO07", "process  List the processes"),
];

/// The `list` output, CR LF terminated lines.
pub fn list() -> String {
    MODULES
        .iter()
        .map(|(id, text)| format!("{id} {text}\r\n"))
        .collect()
}

/// The `help [module]` output: the matching modules (by id, command letter or tool word), or
/// all of them; an unknown module gets `Command not found`.
pub fn help(module: Option<&str>) -> String {
    let Some(m) = module else {
        let mut s = String::from("Available modules (help <module> for one):\r\n");
        s.push_str(&list());
        return s;
    };
    let matches: Vec<_> = MODULES
        .iter()
        .filter(|(id, text)| {
            id.eq_ignore_ascii_case(m) || text.split(' ').next().is_some_and(|w| w == m)
        })
        .collect();
    if matches.is_empty() {
        return "Command not found\r\n".to_string();
    }
    matches
        .iter()
        .map(|(id, text)| format!("{id} {text}\r\n"))
        .collect()
}
