//! The map editor (egui/eframe).

/// Arguments of `tomstar gui`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct GuiArgs {
    /// A map to open.
    pub map: Option<std::path::PathBuf>,
}

/// Opens the editor.
pub fn run(_args: GuiArgs) -> anyhow::Result<u8> {
    anyhow::bail!("the editor is not built yet")
}
