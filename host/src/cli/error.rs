//! The command line's one error type: a message and the exit status it
//! means.

use std::process::ExitCode;

/// Why a subcommand failed: the one-line message for stderr and the exit
/// status.
#[derive(Debug)]
pub struct Error {
    /// The exit status: [`Error::USAGE`], [`Error::DISAGREE`] or
    /// [`Error::INTERRUPTED`].
    pub code: u8,
    /// One line, without the `wmido <subcommand>: ` prefix.
    pub message: String,
}

impl Error {
    /// Bad arguments or unreadable input: the run did not start or wrote
    /// nothing.
    pub const USAGE: u8 = 2;
    /// `wmido verify`: the core and clarabel disagree.
    pub const DISAGREE: u8 = 1;
    /// Ctrl-C: the frames solved before it were written completely.
    pub const INTERRUPTED: u8 = 130;

    /// Bad arguments or input (status 2).
    pub fn usage(message: impl Into<String>) -> Error {
        Error {
            code: Error::USAGE,
            message: message.into(),
        }
    }

    /// The core and clarabel disagree (status 1).
    pub fn disagree(message: impl Into<String>) -> Error {
        Error {
            code: Error::DISAGREE,
            message: message.into(),
        }
    }

    /// Stopped by Ctrl-C (status 130).
    pub fn interrupted(message: impl Into<String>) -> Error {
        Error {
            code: Error::INTERRUPTED,
            message: message.into(),
        }
    }

    /// A parse error as one line naming the problem (clap's first line);
    /// `--help` and `--version` print their text and exit 0 here.
    pub fn from_clap(e: clap::Error) -> Error {
        use clap::error::ErrorKind;
        if matches!(
            e.kind(),
            ErrorKind::DisplayHelp
                | ErrorKind::DisplayVersion
                | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
        ) {
            e.exit();
        }
        let text = e.render().to_string();
        let line = text
            .lines()
            .next()
            .unwrap_or("invalid arguments")
            .trim_start_matches("error: ");
        Error::usage(line)
    }

    /// Prints `<prefix>: <message>` on stderr and returns the exit status.
    pub fn report(&self, prefix: &str) -> ExitCode {
        wmido::note!("{prefix}: {}", self.message);
        ExitCode::from(self.code)
    }
}

/// The library's one-line messages are bad input (status 2).
impl From<String> for Error {
    fn from(message: String) -> Error {
        Error::usage(message)
    }
}
