//! What the tests, benches and examples of this crate share: where the
//! development checkout keeps the converted models and test photographs.

use std::path::{Path, PathBuf};

/// The cache `reference/mediapipe/convert.sh` writes in a development
/// checkout: `$HRC_PERCEPTION_CACHE` when set (the script writes there too),
/// else the workspace's git-ignored `.cache/hrc-perception`. The library's
/// own default (`mediapipe::default_cache_dir`) is the user's cache folder
/// instead; the tests pass this folder explicitly.
pub(crate) fn project_cache_dir() -> PathBuf {
    std::env::var_os(hrc_perception::mediapipe::CACHE_ENV)
        .filter(|v| !v.is_empty())
        .map_or_else(
            || Path::new(env!("CARGO_MANIFEST_DIR")).join("../.cache/hrc-perception"),
            PathBuf::from,
        )
}
