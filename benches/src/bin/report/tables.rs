//! The result tables each criterion bench group writes to `benches/results/<group>.md`,
//! copied into BENCHMARKS.md in name order, each under its own heading.

use std::fmt::Write as _;
use std::path::Path;

/// Every `*.md` in `dir` as `(file stem, text)`, sorted by file name; none when `dir` does
/// not exist (no group has written a table yet).
pub(crate) fn read(dir: &Path) -> Result<Vec<(String, String)>, String> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("{}: {e}", dir.display())),
    };
    let mut paths: Vec<_> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let stem = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_default()
                .to_string();
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            Ok((stem, text))
        })
        .collect()
}

/// The section holding `tables`: a `###` heading per table naming its file, the table's
/// own headings moved three levels down (outside code fences) so they nest under it.
pub(crate) fn section(tables: &[(String, String)]) -> String {
    if tables.is_empty() {
        return String::new();
    }
    let mut md = String::from(
        "## Per-group result tables\n\nEach bench group writes its own table (CPU, date and \
         load in its header; ratios to the peers measured in the same run); they are copied \
         here unchanged but for heading levels.\n\n",
    );
    for (stem, text) in tables {
        let _ = writeln!(md, "### `{stem}` (`benches/results/{stem}.md`)\n");
        let mut in_fence = false;
        for line in text.lines() {
            if line.trim_start().starts_with("```") {
                in_fence = !in_fence;
            }
            if !in_fence && line.starts_with('#') {
                let _ = writeln!(md, "###{line}");
            } else {
                let _ = writeln!(md, "{line}");
            }
        }
        md.push('\n');
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_come_in_name_order_under_their_own_heading() {
        let dir = std::env::temp_dir().join(format!("slicemask-tables-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("small.md"), "# Small\n\n| a |\n|---|\n| 1 |\n").unwrap();
        std::fs::write(dir.join("auto.md"), "# Auto\n```sh\n# not a heading\n```\n").unwrap();
        std::fs::write(dir.join("notes.txt"), "ignored").unwrap();
        let tables = read(&dir).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let names: Vec<&str> = tables.iter().map(|(s, _)| s.as_str()).collect();
        assert_eq!(names, ["auto", "small"]);
        let md = section(&tables);
        let auto = md.find("### `auto` (`benches/results/auto.md`)").unwrap();
        let small = md.find("### `small` (`benches/results/small.md`)").unwrap();
        assert!(auto < small);
        assert!(md.contains("\n#### Auto\n"));
        assert!(md.contains("\n#### Small\n"));
        assert!(
            md.contains("\n# not a heading\n"),
            "code fences are left alone"
        );
        assert!(md.contains("| 1 |"));
    }

    #[test]
    fn no_folder_no_section() {
        let missing = std::env::temp_dir().join("slicemask-no-such-results-folder");
        assert!(read(&missing).unwrap().is_empty());
        assert_eq!(section(&[]), "");
    }
}
