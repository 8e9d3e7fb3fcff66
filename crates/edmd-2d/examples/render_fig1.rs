//! Draws `docs/figures/fig1.png` and `.svg` from `scenes/fig1.json` (the initial state, with
//! velocity arrows). Run from the workspace root:
//! `cargo run -p edmd-2d --example render_fig1`.

use edmd_2d::{render, Format};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("scenes/fig1.json"))?;
    for (format, ext) in [(Format::Png, "png"), (Format::Svg, "svg")] {
        let bytes = render(&text, None, format, true)?;
        let path = root.join(format!("docs/figures/fig1.{ext}"));
        edmd_core::io::write_atomic(&path, &bytes)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
