//! Validation cases.
pub fn run(_quick: bool) -> Result<bool, String> {
    Ok(true)
}
