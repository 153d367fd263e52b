//! The firmware's texts: the power-on banner, `help` and `list` (spec 1.4 and 2.2).

/// The BIOS version `B` reports: the emulator's own version (spec 7, as KiKS did).
pub const BIOS_VERSION: &str = env!("CARGO_PKG_VERSION");
/// The protocol version `B` reports.
pub const PROTOCOL_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The banner printed at power-on and after `restart`, each line ending in CR LF. It follows the
/// Khepera II's layout (spec 1.4) but names the emulator, so nobody mistakes it for a robot.
pub fn banner() -> String {
    let lines = [
        "",
        "khepera-emu: Khepera II firmware emulation (uKOS-style banner)",
        concat!(
            "ROM of minirobot KII emulated by khepera-emu ",
            env!("CARGO_PKG_VERSION")
        ),
        "Serial Communication Protocol",
    ];
    lines.iter().map(|l| format!("{l}\r\n")).collect()
}

/// The protocol modules as `list` prints them (`PRxx` protocol commands, `TOxx` tools).
pub const MODULES: [(&str, &str); 22] = [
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
