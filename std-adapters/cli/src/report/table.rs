//! The main job's report as Markdown: what was built, memory beside the paper's formulas,
//! the ratios ν, and the check table.

use std::fmt;

use slicemask_std::baseline::PaperFormulas;

use super::JobReport;

impl fmt::Display for JobReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.config;
        let m = &self.memory;
        let formulas = PaperFormulas::of(m);
        writeln!(
            f,
            "slicemask main job: p = {} boxes, k = {}, M = {} per axis ({}; {} cells), size {}, seed {}",
            c.objects,
            c.dims,
            slices_text(&self.slices),
            if c.slices.is_some() {
                "from -m"
            } else {
                "chosen for the plain layout"
            },
            m.cells,
            c.size,
            c.seed
        )?;
        writeln!(f, "kernel: {}", self.kernel)?;
        writeln!(
            f,
            "chosen configuration for these boxes (`GrowableMasks::auto`): {}",
            self.chosen
        )?;
        writeln!(f)?;
        writeln!(
            f,
            "| memory | measured bytes | paper formula | formula bytes |"
        )?;
        writeln!(f, "|---|---:|---|---:|")?;
        let w = m.bm_live_bytes / 8;
        writeln!(
            f,
            "| BM slice masks (k·M·W·8 = {}·{}·8) | {} | k·M·p/8 | {:.0} |",
            if self.slices.iter().all(|&s| Some(&s) == self.slices.first()) {
                format!("{}·{}", m.dims, m.slices / m.dims.max(1))
            } else {
                format!("({})", slices_text(&self.slices).replace('×', "+"))
            },
            w,
            m.bm_mask_bytes,
            formulas.bm
        )?;
        writeln!(
            f,
            "| BM live mask (bookkeeping) | {} | | |",
            m.bm_live_bytes
        )?;
        writeln!(
            f,
            "| SS id lists + cell headers | {} + {} = {} | 4·M^k·(pq+2) | {:.0} |",
            self.ss_measured.0,
            self.ss_measured.1,
            self.ss_measured.0 + self.ss_measured.1,
            formulas.ss
        )?;
        writeln!(
            f,
            "| SS total (with per-object ranges) | {} | | |",
            self.ss_measured.2
        )?;
        writeln!(
            f,
            "| RM rows | {} | p·M^k/8 | {:.0} |",
            self.rm_measured.0, formulas.rm
        )?;
        writeln!(
            f,
            "| RM total (with live flags) | {} | | |",
            self.rm_measured.1
        )?;
        writeln!(f)?;
        let (bm, ss, rm) = (
            m.bm_mask_bytes as f64,
            (self.ss_measured.0 + self.ss_measured.1) as f64,
            self.rm_measured.0 as f64,
        );
        writeln!(f, "| ratio | measured | formula |")?;
        writeln!(f, "|---|---:|---:|")?;
        writeln!(f, "| ν1 = SS/RM | {:.3} | {:.3} |", ss / rm, formulas.nu1())?;
        writeln!(f, "| ν2 = SS/BM | {:.2} | {:.2} |", ss / bm, formulas.nu2())?;
        writeln!(f, "| ν3 = RM/BM | {:.2} | {:.2} |", rm / bm, formulas.nu3())?;
        writeln!(f)?;
        writeln!(
            f,
            "average candidates per cell (p·q): {:.3}",
            m.objects_per_cell()
        )?;
        writeln!(f)?;
        writeln!(
            f,
            "| question | asked | answers | BM = SS = RM = brute force |"
        )?;
        writeln!(f, "|---|---:|---:|---|")?;
        for check in &self.checks {
            let verdict = if check.passed { "pass" } else { "FAIL" };
            writeln!(
                f,
                "| {} | {} | {} | {verdict} |",
                check.question, check.count, check.answers
            )?;
        }
        writeln!(f)?;
        let verdict = if self.passed() {
            "all checks passed"
        } else {
            "SOME CHECKS FAILED"
        };
        write!(f, "{verdict}")
    }
}

/// `16` when every axis has 16 slices, else `20×16×16`.
fn slices_text(slices: &[usize]) -> String {
    match slices.first() {
        Some(first) if slices.iter().all(|s| s == first) => first.to_string(),
        _ => slices
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join("×"),
    }
}
