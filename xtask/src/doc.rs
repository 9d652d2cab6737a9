//! A tiny document model rendered both as Markdown and as one
//! self-contained HTML page (figures inline as SVG).

use std::fmt::Write as _;

/// One block of the report.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Block {
    /// A heading of level 1–4.
    Heading(u8, String),
    /// A paragraph; `` `code` `` spans become `<code>` in HTML.
    Para(String),
    /// A bulleted list.
    List(Vec<String>),
    /// A table with a header row.
    Table {
        /// Column titles.
        header: Vec<String>,
        /// Rows, each as long as the header.
        rows: Vec<Vec<String>>,
    },
    /// A figure: the Markdown links the PNG (and the SVG), the HTML inlines
    /// the SVG text.
    Figure {
        /// Caption.
        caption: String,
        /// Path of the PNG relative to the report.
        png: String,
        /// Path of the SVG relative to the report.
        svg: String,
        /// The SVG document itself.
        svg_text: String,
    },
    /// A preformatted block (for example the scenario TOML).
    Code(String),
}

/// Renders `blocks` as GitHub-flavoured Markdown.
pub(crate) fn markdown(blocks: &[Block]) -> String {
    let mut out = String::new();
    for block in blocks {
        match block {
            Block::Heading(level, text) => {
                let _ = writeln!(out, "{} {text}\n", "#".repeat(usize::from(*level)));
            }
            Block::Para(text) => {
                let _ = writeln!(out, "{text}\n");
            }
            Block::List(items) => {
                for item in items {
                    let _ = writeln!(out, "- {item}");
                }
                out.push('\n');
            }
            Block::Table { header, rows } => {
                let cell = |s: &str| s.replace('|', "\\|");
                let _ = writeln!(
                    out,
                    "| {} |",
                    header
                        .iter()
                        .map(|h| cell(h))
                        .collect::<Vec<_>>()
                        .join(" | ")
                );
                let _ = writeln!(out, "|{}", "---|".repeat(header.len()));
                for row in rows {
                    let _ = writeln!(
                        out,
                        "| {} |",
                        row.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | ")
                    );
                }
                out.push('\n');
            }
            Block::Figure {
                caption, png, svg, ..
            } => {
                let _ = writeln!(out, "![{caption}]({png})\n\n*{caption}* ([SVG]({svg}))\n");
            }
            Block::Code(text) => {
                let _ = writeln!(out, "```text\n{}\n```\n", text.trim_end());
            }
        }
    }
    out
}

/// Renders `blocks` as one self-contained HTML page titled `title`.
pub(crate) fn html(title: &str, blocks: &[Block]) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n\
         <style>\nbody{{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;line-height:1.45}}\n\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #999;padding:0.25em 0.6em;text-align:right}}\n\
         th{{background:#eee}}td:first-child,th:first-child{{text-align:left}}\n\
         figure{{margin:1.5em 0}}figure svg{{max-width:100%;height:auto;border:1px solid #ddd}}\n\
         figcaption{{font-style:italic}}pre{{background:#f6f6f6;padding:0.8em;overflow-x:auto}}\n\
         code{{background:#f2f2f2;padding:0 0.2em}}\n</style>\n</head>\n<body>\n",
        escape(title)
    );
    for block in blocks {
        match block {
            Block::Heading(level, text) => {
                let l = (*level).clamp(1, 6);
                let _ = writeln!(out, "<h{l}>{}</h{l}>", inline(text));
            }
            Block::Para(text) => {
                let _ = writeln!(out, "<p>{}</p>", inline(text));
            }
            Block::List(items) => {
                out.push_str("<ul>\n");
                for item in items {
                    let _ = writeln!(out, "<li>{}</li>", inline(item));
                }
                out.push_str("</ul>\n");
            }
            Block::Table { header, rows } => {
                out.push_str("<table>\n<tr>");
                for h in header {
                    let _ = write!(out, "<th>{}</th>", inline(h));
                }
                out.push_str("</tr>\n");
                for row in rows {
                    out.push_str("<tr>");
                    for c in row {
                        let _ = write!(out, "<td>{}</td>", inline(c));
                    }
                    out.push_str("</tr>\n");
                }
                out.push_str("</table>\n");
            }
            Block::Figure {
                caption, svg_text, ..
            } => {
                let _ = writeln!(
                    out,
                    "<figure>\n{}\n<figcaption>{}</figcaption>\n</figure>",
                    strip_xml_declaration(svg_text),
                    inline(caption)
                );
            }
            Block::Code(text) => {
                let _ = writeln!(out, "<pre>{}</pre>", escape(text.trim_end()));
            }
        }
    }
    out.push_str("</body>\n</html>\n");
    out
}

/// HTML-escapes `s`.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

/// Escapes `s` and turns `` `code` `` spans and `**bold**` into HTML.
fn inline(s: &str) -> String {
    let escaped = escape(s);
    let mut out = String::with_capacity(escaped.len());
    for (i, part) in escaped.split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(out, "<code>{part}</code>");
        } else {
            for (k, piece) in part.split("**").enumerate() {
                if k % 2 == 1 {
                    let _ = write!(out, "<strong>{piece}</strong>");
                } else {
                    out.push_str(piece);
                }
            }
        }
    }
    out
}

fn strip_xml_declaration(svg: &str) -> &str {
    let s = svg.trim_start();
    if s.starts_with("<?xml") {
        s.find("?>").map_or(s, |i| s[i + 2..].trim_start())
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<Block> {
        vec![
            Block::Heading(1, "Title <x>".into()),
            Block::Para("Use `cargo xtask` **now** & later".into()),
            Block::List(vec!["one".into(), "two".into()]),
            Block::Table {
                header: vec!["a".into(), "b|c".into()],
                rows: vec![vec!["1".into(), "2".into()]],
            },
            Block::Figure {
                caption: "Fig".into(),
                png: "figures/f.png".into(),
                svg: "figures/f.svg".into(),
                svg_text: "<?xml version=\"1.0\"?>\n<svg viewBox=\"0 0 1 1\"></svg>".into(),
            },
            Block::Code("k = 1\n".into()),
        ]
    }

    #[test]
    fn markdown_renders_every_block() {
        let md = markdown(&sample());
        assert!(md.starts_with("# Title <x>\n"));
        assert!(md.contains("| a | b\\|c |\n|---|---|\n| 1 | 2 |"));
        assert!(md.contains("![Fig](figures/f.png)"));
        assert!(md.contains("- one\n- two\n"));
        assert!(md.contains("```text\nk = 1\n```"));
    }

    #[test]
    fn html_is_escaped_and_inlines_the_svg() {
        let h = html("T", &sample());
        assert!(h.contains("<h1>Title &lt;x&gt;</h1>"));
        assert!(h.contains("<p>Use <code>cargo xtask</code> <strong>now</strong> &amp; later</p>"));
        assert!(h.contains("<figure>\n<svg viewBox"));
        assert!(!h.contains("<?xml"));
        assert!(
            !h.contains("figures/f.png"),
            "the page needs no external file"
        );
        assert!(h.trim_end().ends_with("</html>"));
    }
}
