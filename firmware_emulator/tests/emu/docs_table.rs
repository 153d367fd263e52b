//! The protocol table of `docs/protocol.md` agrees with the binary: every row's commands, sent
//! in the table's order to the emulator the text names, get the reply the row shows.

use crate::common::Emu;

/// Where the table lives.
const DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
/// The header that starts the table.
const HEADER: &str = "| Host sends | Robot answers |";

/// What a row says the robot answers.
#[derive(Debug, PartialEq)]
enum Answer {
    Line(String),
    SeveralLines,
    Nothing,
}

/// The text between backticks, in order.
fn quoted(cell: &str) -> Vec<String> {
    cell.split('`')
        .skip(1)
        .step_by(2)
        .map(|s| s.trim_end_matches('⏎').to_string())
        .collect()
}

fn rows(doc: &str) -> Vec<(Vec<String>, Answer)> {
    let mut lines = doc.lines().skip_while(|l| !l.starts_with(HEADER));
    assert!(
        lines.next().is_some(),
        "no table starting {HEADER:?} in {DOC}"
    );
    lines
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').collect();
            let (commands, reply) = (quoted(cells[1]), cells[2]);
            let answer = match quoted(reply).as_slice() {
                [one] => Answer::Line(one.clone()),
                [] if reply.contains("several lines") => Answer::SeveralLines,
                [] if reply.contains("no reply") => Answer::Nothing,
                other => panic!("row {l:?}: cannot read the reply cell {other:?}"),
            };
            (commands, answer)
        })
        .collect()
}

#[test]
fn every_row_of_the_protocol_table_is_what_the_emulator_answers() {
    let doc = std::fs::read_to_string(DOC).expect("reading docs/protocol.md");
    let table = rows(&doc);
    assert!(table.len() >= 20, "{} rows", table.len());
    let emu = Emu::link_clock("empty");
    let mut c = emu.client();
    let mut wrong = Vec::new();
    for (commands, answer) in &table {
        assert!(!commands.is_empty(), "a row without a command: {answer:?}");
        for command in commands {
            let lines = if command == "B" {
                vec![c.ask("B")]
            } else {
                c.ask_lines(command)
            };
            let ok = match answer {
                Answer::Line(want) => lines.len() == 1 && &lines[0] == want,
                Answer::SeveralLines => lines.len() >= 2,
                Answer::Nothing => lines.is_empty(),
            };
            if !ok {
                wrong.push(format!("{command}: table {answer:?}, emulator {lines:?}"));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{DOC} disagrees with khepera-emu:\n{}",
        wrong.join("\n")
    );
}
