//! Numbers as the report prints them: times, bytes, ratios, object counts, crossovers.

use std::fmt::Write as _;

pub(crate) fn fmt_ns(ns: f64) -> String {
    let (v, unit) = if ns < 1e3 {
        (ns, "ns")
    } else if ns < 1e6 {
        (ns / 1e3, "µs")
    } else if ns < 1e9 {
        (ns / 1e6, "ms")
    } else {
        (ns / 1e9, "s")
    };
    if v >= 100.0 {
        format!("{v:.0} {unit}")
    } else if v >= 10.0 {
        format!("{v:.1} {unit}")
    } else {
        format!("{v:.2} {unit}")
    }
}

pub(crate) fn fmt_bytes(b: f64) -> String {
    if b < 1024.0 {
        format!("{b:.0} B")
    } else if b < 1024.0 * 1024.0 {
        format!("{:.1} KiB", b / 1024.0)
    } else if b < 1024.0 * 1024.0 * 1024.0 {
        format!("{:.1} MiB", b / 1024.0 / 1024.0)
    } else {
        format!("{:.2} GiB", b / 1024.0 / 1024.0 / 1024.0)
    }
}

/// Whether a ratio `other / bm` says BM loses: below 1 once printed to two decimals (a
/// ratio that prints as 1.00× is a tie).
pub(crate) fn loses(r: f64) -> bool {
    r < 0.995
}

/// `other / bm`: above 1 BM is faster (or smaller); bold where BM loses.
pub(crate) fn fmt_ratio(r: f64) -> String {
    let s = if r >= 100.0 {
        format!("{r:.0}×")
    } else if r >= 10.0 {
        format!("{r:.1}×")
    } else {
        format!("{r:.2}×")
    };
    if loses(r) {
        format!("**{s}**")
    } else {
        s
    }
}

pub(crate) fn fmt_p(p: f64) -> String {
    if p >= 1e4 {
        format!("{:.1e}", p).replace("e", "·10^")
    } else {
        format!("{p:.0}")
    }
}

/// The p from which on the tree stays faster (`ratio` < 1 at every larger measured p),
/// log-log interpolated between the two measured p around the last fall through 1×; or
/// why there is none. Dips below 1× that recover are named, since noise can cause them.
pub(crate) fn crossing(pts: &[(f64, f64)]) -> String {
    let dips: Vec<String> = pts
        .iter()
        .filter(|&&(_, r)| loses(r))
        .map(|&(p, _)| fmt_p(p))
        .collect();
    let last = pts[pts.len() - 1];
    if !loses(last.1) {
        let mut out = format!("none up to p = {}", fmt_p(last.0));
        if !dips.is_empty() {
            let _ = write!(out, " (below 1× only at p = {})", dips.join(", "));
        }
        return out;
    }
    // The last i with ratio >= 1: the tree is faster at every p after it.
    match pts.iter().rposition(|&(_, r)| !loses(r)) {
        None => format!("below p = {} (the tree is faster already)", fmt_p(pts[0].0)),
        Some(i) => {
            let ((p0, r0), (p1, r1)) = (pts[i], pts[i + 1]);
            let t = r0.ln() / (r0.ln() - r1.ln());
            let p = (p0.ln() + t * (p1.ln() - p0.ln())).exp();
            let earlier: Vec<&String> = dips.iter().take_while(|d| **d != fmt_p(p1)).collect();
            let mut out = format!("**≈ {}**", fmt_p(p));
            if !earlier.is_empty() {
                let _ = write!(
                    out,
                    " (also below 1× at p = {})",
                    earlier
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            out
        }
    }
}
