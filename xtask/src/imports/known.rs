//! Circles allowed for now (none are left): an entry allows one circle only while it
//! exists exactly as listed: a circle that is not listed fails the check, and so does an
//! entry whose circle has changed or gone ("stale"), so this list can only shrink. Remove
//! an entry together with the change that removes its circle.

/// A circle allowed for now: the crate (package and target name) and its modules.
#[derive(Debug)]
pub struct Known {
    pub package: &'static str,
    pub target: &'static str,
    pub modules: &'static [&'static str],
}

pub const KNOWN: &[Known] = &[];
