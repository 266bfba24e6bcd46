//! The names and storage of the pre- and post-condition scripts of a node (the scripts run
//! in `conditions.rs`).

use crate::script::Script;

/// The order of BT.CPP's `PreCond` enum.
pub(crate) const PRE_NAMES: [&str; 4] = ["_failureIf", "_successIf", "_skipIf", "_while"];
/// The order of BT.CPP's `PostCond` enum.
pub(crate) const POST_NAMES: [&str; 4] = ["_onHalted", "_onFailure", "_onSuccess", "_post"];

/// The pre- and post-condition scripts of a node.
#[derive(Debug, Default)]
pub(crate) struct Conditions {
    pub(crate) pre: [Option<Script>; 4],
    pub(crate) post: [Option<Script>; 4],
}
