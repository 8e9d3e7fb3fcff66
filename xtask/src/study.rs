//! The effective-restitution study (issue 4). Placeholder until the study lands.

/// `cargo xtask study restitution`.
pub fn restitution(_quick: bool) -> Result<bool, String> {
    Err("the restitution study is not implemented yet".into())
}
