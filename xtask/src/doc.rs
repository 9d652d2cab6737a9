//! A tiny document model rendered both as Markdown and as one
//! self-contained HTML page (figures inline as SVG).
//!
//! The page has a table of contents ([`Block::Contents`]) whose links are
//! the headings' anchors, the same as GitHub gives the Markdown headings
//! ([`slug`]); sections marked [`Block::Collapsed`] are closed `<details>`
//! in HTML and ordinary headings in Markdown. Table columns whose cells are
//! all numbers are right-aligned, others left-aligned, and every table
//! scrolls inside its own box rather than widening the page.

use std::collections::HashMap;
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
    /// A section shown closed: in HTML a `<details>` whose summary is the
    /// heading, in Markdown the heading followed by the blocks.
    Collapsed {
        /// Heading level, 2–4.
        level: u8,
        /// Heading text.
        title: String,
        /// The section's content.
        blocks: Vec<Block>,
    },
    /// The table of contents: a link to every heading of level 2 and 3 in
    /// the document (collapsed sections included), level 3 nested under
    /// its level 2.
    Contents,
}

/// A heading of the document: level, text and anchor.
#[derive(Debug, Clone, PartialEq)]
struct Anchor {
    level: u8,
    title: String,
    id: String,
}

/// The anchor GitHub gives a Markdown heading `title`: lower case, every
/// character other than a letter, digit, `_`, `-` or space dropped, spaces
/// turned into `-`.
pub(crate) fn slug(title: &str) -> String {
    title
        .chars()
        .flat_map(char::to_lowercase)
        .filter_map(|c| match c {
            ' ' => Some('-'),
            '-' | '_' => Some(c),
            c if c.is_alphanumeric() => Some(c),
            _ => None,
        })
        .collect()
}

/// Every heading of `blocks` in document order with its anchor: the
/// [`slug`], with `-1`, `-2`, … appended to a repeat, as GitHub does.
fn outline(blocks: &[Block]) -> Vec<Anchor> {
    fn walk(blocks: &[Block], seen: &mut HashMap<String, usize>, out: &mut Vec<Anchor>) {
        for block in blocks {
            let (level, title) = match block {
                Block::Heading(level, title) | Block::Collapsed { level, title, .. } => {
                    (*level, title)
                }
                _ => continue,
            };
            let base = slug(title);
            let mut id = base.clone();
            while seen.contains_key(&id) {
                let n = seen.entry(base.clone()).or_insert(0);
                *n += 1;
                id = format!("{base}-{n}");
            }
            seen.insert(id.clone(), 0);
            out.push(Anchor {
                level,
                title: title.clone(),
                id,
            });
            if let Block::Collapsed { blocks, .. } = block {
                walk(blocks, seen, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(blocks, &mut HashMap::new(), &mut out);
    out
}

/// The anchors of `outline` in the table of contents: levels 2 and 3,
/// each level 3 under the level 2 before it (one before any level 2 is
/// listed on its own).
fn contents(outline: &[Anchor]) -> Vec<(&Anchor, Vec<&Anchor>)> {
    let mut out: Vec<(&Anchor, Vec<&Anchor>)> = Vec::new();
    for a in outline {
        match (a.level, out.last_mut()) {
            (2, _) | (3, None) => out.push((a, Vec::new())),
            (3, Some((_, children))) => children.push(a),
            _ => {}
        }
    }
    out
}

/// The anchors of the headings, handed out in document order while
/// rendering.
struct Anchors<'a> {
    all: &'a [Anchor],
    next: usize,
}

impl Anchors<'_> {
    /// The anchor of the next heading.
    fn take(&mut self) -> &str {
        let id = self.all.get(self.next).map_or("", |a| a.id.as_str());
        self.next += 1;
        id
    }
}

/// Renders `blocks` as GitHub-flavoured Markdown.
pub(crate) fn markdown(blocks: &[Block]) -> String {
    let all = outline(blocks);
    let mut out = String::new();
    markdown_blocks(&mut out, blocks, &all);
    out
}

fn markdown_heading(out: &mut String, level: u8, text: &str) {
    let _ = writeln!(out, "{} {text}\n", "#".repeat(usize::from(level)));
}

fn markdown_blocks(out: &mut String, blocks: &[Block], outline: &[Anchor]) {
    for block in blocks {
        match block {
            Block::Heading(level, text) => markdown_heading(out, *level, text),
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
            Block::Collapsed {
                level,
                title,
                blocks,
            } => {
                markdown_heading(out, *level, title);
                markdown_blocks(out, blocks, outline);
            }
            Block::Contents => {
                out.push_str("**Contents**\n\n");
                let link = |a: &Anchor| format!("[{}](#{})", markdown_link_text(&a.title), a.id);
                for (top, children) in contents(outline) {
                    let _ = writeln!(out, "- {}", link(top));
                    for c in children {
                        let _ = writeln!(out, "  - {}", link(c));
                    }
                }
                out.push('\n');
            }
        }
    }
}

/// `title` as the text of a Markdown link (brackets escaped).
fn markdown_link_text(title: &str) -> String {
    title.replace('[', "\\[").replace(']', "\\]")
}

/// The page's style sheet.
const STYLE: &str = "\
body{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;line-height:1.45}
.table{max-width:100%;overflow-x:auto;margin:1em 0}
table{border-collapse:collapse}
td,th{border:1px solid #999;padding:0.25em 0.6em;text-align:left;vertical-align:top;overflow-wrap:break-word}
th{background:#eee;vertical-align:bottom}
td.r,th.r{text-align:right}td.n{white-space:nowrap;font-variant-numeric:tabular-nums}
tr:nth-child(even) td{background:#f8f8f8}
figure{margin:1.5em 0}figure svg{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-style:italic}pre{background:#f6f6f6;padding:0.8em;overflow-x:auto}
code{background:#f2f2f2;padding:0 0.2em}
details{border:1px solid #ccc;border-radius:4px;margin:1em 0;padding:0 1em}
details[open]{padding-bottom:0.5em}
summary{cursor:pointer;padding:0.5em 0}
summary>h2,summary>h3,summary>h4{display:inline;margin:0}
nav.contents{background:#f6f6f6;border:1px solid #ddd;border-radius:4px;padding:0.5em 1em;margin:1em 0}
nav.contents ul{margin:0.3em 0;padding-left:1.5em}
nav.contents li ul{display:inline;padding:0}
nav.contents li li{display:inline}
nav.contents li li+li:before{content:\" · \"}
nav.contents li>ul:before{content:\": \"}
nav.contents button{margin-left:1em}
";

/// Opens the closed sections around a linked heading, and the buttons of
/// the table of contents.
const SCRIPT: &str = "\
function openTo(id){var e=document.getElementById(id);if(!e)return;\
for(var p=e;p;p=p.parentElement){if(p.tagName==='DETAILS')p.open=true;}e.scrollIntoView();}
function onHash(){if(location.hash.length>1)openTo(decodeURIComponent(location.hash.slice(1)));}
function setAll(o){document.querySelectorAll('details').forEach(function(d){d.open=o;});}
document.querySelectorAll('a[href^=\"#\"]').forEach(function(a){a.addEventListener('click',\
function(){openTo(decodeURIComponent(a.getAttribute('href').slice(1)));});});
window.addEventListener('hashchange',onHash);onHash();
";

/// Renders `blocks` as one self-contained HTML page titled `title`.
pub(crate) fn html(title: &str, blocks: &[Block]) -> String {
    let all = outline(blocks);
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n",
        escape(title)
    );
    let mut anchors = Anchors { all: &all, next: 0 };
    html_blocks(&mut out, blocks, &mut anchors);
    let _ = write!(out, "<script>\n{SCRIPT}</script>\n</body>\n</html>\n");
    out
}

fn html_blocks(out: &mut String, blocks: &[Block], anchors: &mut Anchors<'_>) {
    for block in blocks {
        match block {
            Block::Heading(level, text) => {
                let l = (*level).clamp(1, 6);
                // The title (level 1) is not in the contents and has no anchor.
                let id = anchors.take();
                let id = if l == 1 {
                    String::new()
                } else {
                    format!(" id=\"{}\"", escape(id))
                };
                let _ = writeln!(out, "<h{l}{id}>{}</h{l}>", inline(text));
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
            Block::Table { header, rows } => html_table(out, header, rows),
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
            Block::Collapsed {
                level,
                title,
                blocks,
            } => {
                let l = (*level).clamp(1, 6);
                let _ = writeln!(
                    out,
                    "<details id=\"{}\">\n<summary><h{l}>{}</h{l}></summary>",
                    escape(anchors.take()),
                    inline(title)
                );
                html_blocks(out, blocks, anchors);
                out.push_str("</details>\n");
            }
            Block::Contents => {
                out.push_str(
                    "<nav class=\"contents\">\n<strong>Contents</strong>\
                     <button type=\"button\" onclick=\"setAll(true)\">Expand all</button>\
                     <button type=\"button\" onclick=\"setAll(false)\">Collapse all</button>\n<ul>\n",
                );
                let link =
                    |a: &Anchor| format!("<a href=\"#{}\">{}</a>", escape(&a.id), inline(&a.title));
                for (top, children) in contents(anchors.all) {
                    let _ = write!(out, "<li>{}", link(top));
                    if !children.is_empty() {
                        out.push_str("<ul>");
                        for c in children {
                            let _ = write!(out, "<li>{}</li>", link(c));
                        }
                        out.push_str("</ul>");
                    }
                    out.push_str("</li>\n");
                }
                out.push_str("</ul>\n</nav>\n");
            }
        }
    }
}

/// A table inside its own scrolling box; numeric columns right-aligned.
fn html_table(out: &mut String, header: &[String], rows: &[Vec<String>]) {
    let numeric: Vec<bool> = (0..header.len())
        .map(|j| numeric_column(rows.iter().filter_map(|r| r.get(j)).map(String::as_str)))
        .collect();
    out.push_str("<div class=\"table\"><table>\n<tr>");
    for (j, h) in header.iter().enumerate() {
        let class = if numeric[j] { " class=\"r\"" } else { "" };
        let _ = write!(out, "<th{class}>{}</th>", breakable(&inline(h)));
    }
    out.push_str("</tr>\n");
    for row in rows {
        out.push_str("<tr>");
        for (j, c) in row.iter().enumerate() {
            let class = match (numeric.get(j).copied().unwrap_or(false), numeric_cell(c)) {
                (true, true) => " class=\"r n\"",
                (true, false) => " class=\"r\"",
                (false, _) => "",
            };
            let _ = write!(out, "<td{class}>{}</td>", inline(c));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table></div>\n");
}

/// Whether `cell` is a number or numbers: digits, decimal points, signs,
/// exponents and `/` between them (`0.00482`, `0.01149 / 0.00598`,
/// `1.2e-5`), bold or not.
pub(crate) fn numeric_cell(cell: &str) -> bool {
    let t = cell.trim().trim_matches('*').trim();
    t.chars().any(|c| c.is_ascii_digit())
        && t.chars()
            .all(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | '/' | ' ' | '−'))
}

/// Whether a column of `cells` is numeric: at least one number, and every
/// other cell empty or a placeholder (`—`, `∞`, `failed…`).
fn numeric_column<'a>(cells: impl Iterator<Item = &'a str>) -> bool {
    let mut any = false;
    for c in cells {
        if numeric_cell(c) {
            any = true;
        } else if !matches!(c.trim(), "" | "—" | "∞") && !c.trim().starts_with("failed") {
            return false;
        }
    }
    any
}

/// Rendered header text `s` with a line-break opportunity after each `.`
/// or `_` that joins two words (`approximator.<wbr>width_<wbr>scale`).
fn breakable(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars().peekable();
    while let Some(c) = chars.next() {
        out.push(c);
        if matches!(c, '.' | '_') && chars.peek().is_some_and(char::is_ascii_alphabetic) {
            out.push_str("<wbr>");
        }
    }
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

    /// A report-like document: contents, open and closed sections, nested
    /// closed sections and a repeated heading.
    fn sectioned() -> Vec<Block> {
        let table = Block::Table {
            header: vec!["Name".into(), "RMSE".into(), "Note".into()],
            rows: vec![
                vec!["RBF".into(), "0.01149 / 0.00598".into(), "long text".into()],
                vec!["**CMAC**".into(), "—".into(), "failed".into()],
                vec!["PD".into(), "1.2e-5".into(), "3".into()],
            ],
        };
        vec![
            Block::Heading(1, "Report".into()),
            Block::Contents,
            Block::Heading(2, "Table 1, side by side".into()),
            table.clone(),
            Block::Heading(2, "Figures".into()),
            Block::Collapsed {
                level: 3,
                title: "Further figures (not in the paper)".into(),
                blocks: vec![Block::Para("more".into())],
            },
            Block::Collapsed {
                level: 2,
                title: "Tuning record".into(),
                blocks: vec![
                    Block::Para("intro".into()),
                    Block::Collapsed {
                        level: 3,
                        title: "RBF".into(),
                        blocks: vec![table],
                    },
                    Block::Collapsed {
                        level: 3,
                        title: "RBF".into(),
                        blocks: vec![Block::Code("x".into())],
                    },
                ],
            },
        ]
    }

    /// The values of `attr="…"` in `html`, in order.
    fn attributes(html: &str, attr: &str) -> Vec<String> {
        let key = format!("{attr}=\"");
        html.match_indices(&key)
            .filter_map(|(i, _)| {
                let rest = &html[i + key.len()..];
                rest.find('"').map(|end| rest[..end].to_owned())
            })
            .collect()
    }

    /// The links of `html` that point at no `id` of the page.
    fn dangling_links(html: &str) -> Vec<String> {
        let ids = attributes(html, "id");
        attributes(html, "href")
            .into_iter()
            .filter_map(|h| h.strip_prefix('#').map(str::to_owned))
            .filter(|h| !ids.contains(h))
            .collect()
    }

    #[test]
    fn anchors_are_githubs_heading_slugs_and_repeats_are_numbered() {
        assert_eq!(slug("Table 1, side by side"), "table-1-side-by-side");
        assert_eq!(
            slug("Diagnostic: TFCMAC with an affine consequent (not the paper's)"),
            "diagnostic-tfcmac-with-an-affine-consequent-not-the-papers"
        );
        assert_eq!(
            slug("Plant: all three printed (M22, V21, G1)"),
            "plant-all-three-printed-m22-v21-g1"
        );
        assert_eq!(slug("Figs. 4–8"), "figs-48");
        let ids: Vec<String> = outline(&sectioned()).into_iter().map(|a| a.id).collect();
        assert_eq!(
            ids,
            [
                "report",
                "table-1-side-by-side",
                "figures",
                "further-figures-not-in-the-paper",
                "tuning-record",
                "rbf",
                "rbf-1"
            ]
        );
        // GitHub's numbering skips a suffix that a heading already took.
        let taken = outline(&[
            Block::Heading(2, "a 1".into()),
            Block::Heading(2, "a".into()),
            Block::Heading(2, "a".into()),
        ]);
        let ids: Vec<&str> = taken.iter().map(|a| a.id.as_str()).collect();
        assert_eq!(ids, ["a-1", "a", "a-2"]);
    }

    #[test]
    fn every_contents_link_points_at_an_id_of_the_page() {
        let h = html("T", &sectioned());
        let links = attributes(&h, "href");
        assert_eq!(
            links,
            [
                "#table-1-side-by-side",
                "#figures",
                "#further-figures-not-in-the-paper",
                "#tuning-record",
                "#rbf",
                "#rbf-1"
            ],
            "levels 2 and 3, in order, the h1 left out"
        );
        assert_eq!(dangling_links(&h), Vec::<String>::new());
        let ids = attributes(&h, "id");
        let mut unique = ids.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), ids.len(), "ids are unique: {ids:?}");
        // The checker itself: a link to a missing id is caught.
        let broken = h.replace("id=\"rbf-1\"", "id=\"elsewhere\"");
        assert_eq!(dangling_links(&broken), ["rbf-1"]);
    }

    #[test]
    fn every_details_is_closed_and_the_open_sections_are_not_in_one() {
        let h = html("T", &sectioned());
        assert_eq!(h.matches("<details").count(), 4, "{h}");
        assert_eq!(h.matches("</details>").count(), 4);
        let open = |h: &str| {
            h.match_indices("<details")
                .filter(|(i, _)| {
                    h[*i..]
                        .split('>')
                        .next()
                        .is_some_and(|t| t.contains("open"))
                })
                .count()
        };
        assert_eq!(open(&h), 0, "a <details> is open: {h}");
        assert_eq!(open(&h.replace("<details id", "<details open id")), 4);
        let table1 = h
            .find("<h2 id=\"table-1-side-by-side\">")
            .expect("Table 1 heading");
        let first_details = h.find("<details").expect("a details");
        assert!(
            table1 < first_details && h[..table1].matches("<details").count() == 0,
            "Table 1 is outside every <details>"
        );
        assert!(h.contains(
            "<details id=\"tuning-record\">\n<summary><h2>Tuning record</h2></summary>\n<p>intro</p>"
        ));
    }

    #[test]
    fn markdown_sections_are_headings_and_the_contents_links_github_anchors() {
        let md = markdown(&sectioned());
        assert!(
            md.contains("## Tuning record\n\nintro\n\n### RBF\n\n| Name |"),
            "{md}"
        );
        assert!(md.contains(
            "**Contents**\n\n- [Table 1, side by side](#table-1-side-by-side)\n- [Figures](#figures)\n  - [Further figures (not in the paper)](#further-figures-not-in-the-paper)\n- [Tuning record](#tuning-record)\n  - [RBF](#rbf)\n  - [RBF](#rbf-1)\n\n"
        ), "{md}");
        assert!(!md.contains("<details"), "Markdown has no HTML");
    }

    #[test]
    fn number_columns_are_right_aligned_and_text_columns_left_aligned() {
        let h = html("T", &sectioned());
        assert!(
            h.contains("<div class=\"table\"><table>"),
            "tables scroll in their box"
        );
        assert!(
            h.contains(
                "<tr><th>Name</th><th class=\"r\">RMSE</th><th>Note</th></tr>\n\
             <tr><td>RBF</td><td class=\"r n\">0.01149 / 0.00598</td><td>long text</td></tr>\n\
             <tr><td><strong>CMAC</strong></td><td class=\"r\">—</td><td>failed</td></tr>\n\
             <tr><td>PD</td><td class=\"r n\">1.2e-5</td><td>3</td></tr>"
            ),
            "{h}"
        );
        assert!(numeric_cell("0.00482") && numeric_cell("**12**") && numeric_cell("-1.5e-3"));
        assert!(!numeric_cell("lewis") && !numeric_cell("j1 no") && !numeric_cell("—"));
        assert!(!numeric_cell("0 (before tuning)") && !numeric_cell(""));
        assert_eq!(
            breakable("approximator.width_scale (0.5)"),
            "approximator.<wbr>width_<wbr>scale (0.5)"
        );
    }
}
