//! The console: commands typed on standard input while `macsph run --console` runs, one reply
//! line each on standard output. Standard input need not be a terminal: commands can be piped
//! in. At its end the console closes quietly and the run goes on.

use std::io::{self, Write};
use std::thread::JoinHandle;

use super::lines::{Line, LineReader, MAX_LINE};
use super::{Remote, Source};

/// Read commands from standard input on a thread of its own.
pub fn spawn(remote: Remote) -> io::Result<JoinHandle<()>> {
    std::thread::Builder::new()
        .name("console".into())
        .spawn(move || serve(io::stdin().lock(), io::stdout(), &remote))
}

/// Answer each line of `input` on `output` until the input ends or the run has ended.
pub fn serve(input: impl io::Read, mut output: impl Write, remote: &Remote) {
    let mut lines = LineReader::new(input);
    while let Ok(Some(line)) = lines.next_line() {
        let reply = match line {
            Line::Text(l) if l.trim().is_empty() => continue,
            Line::Text(l) => remote.submit(&l, Source::Console),
            Line::TooLong => format!("error line longer than {MAX_LINE} bytes: ignored"),
        };
        if writeln!(output, "{reply}")
            .and_then(|_| output.flush())
            .is_err()
            || remote.ended()
        {
            break;
        }
    }
}
