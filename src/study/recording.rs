//! The study's charts and table in a Rerun recording, to browse beside the fluid: one entity
//! per study (`study/<name>`), its charts as images under it and its table as a document.

use std::path::Path;

/// A study's figures for the recording.
pub struct StudyFigures<'a> {
    pub name: &'a str,
    /// `(measure, PNG bytes)`.
    pub charts: Vec<(&'a str, Vec<u8>)>,
    /// The study's Markdown table.
    pub table: String,
}

/// Write `figures` to an `.rrd` file.
pub fn write(path: &Path, figures: &[StudyFigures]) -> anyhow::Result<()> {
    let rec = rerun::RecordingStreamBuilder::new("macsph_study")
        .save(path)
        .map_err(|e| anyhow::anyhow!("cannot write the recording {}: {e}", path.display()))?;
    for f in figures {
        rec.log_static(
            format!("study/{}/table", f.name),
            &rerun::TextDocument::from_markdown(f.table.clone()),
        )?;
        for (measure, png) in &f.charts {
            rec.log_static(
                format!("study/{}/{measure}", f.name),
                &rerun::EncodedImage::from_file_contents(png.clone()),
            )?;
        }
    }
    rec.flush_blocking()?;
    Ok(())
}
