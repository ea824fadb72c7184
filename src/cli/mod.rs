//! The command line's parts that are not the subcommands themselves: arguments and
//! failures. Part of the `curvetess` binary only; the library does not carry it.

pub(crate) mod args;
pub(crate) mod failure;
pub(crate) mod progress;
